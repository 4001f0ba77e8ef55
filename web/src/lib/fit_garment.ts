// fitGarment(): the library's one call. The caller's side only turns the inputs into messages
// (URLs made absolute, files as bytes) and waits; everything else runs in a worker (fit_host.ts),
// so a page stays responsive and the WASM core loads only when a fit is asked for. The two
// entries, index.ts (browser) and node.ts (Node), supply the worker and the URL base.
import type { FitReport, GirthTarget, Stage } from '../core/core';
import type { MeshData, SkeletonData } from '../io/types';
import type { FitPhase, FitWorkerMessage, FitWorkerRequest, WireFile, WireMesh } from './protocol';

export type { FitReport, GirthTarget, Stage, MeshData, SkeletonData, FitPhase };
/** The package's version (semver), as `garment-fit --version` prints it and fit reports carry it. */
export { version } from '../version';

/** A parsed mesh: xyz per vertex (metres, +Y up, facing +Z), three vertex indices per triangle. */
export interface MeshArrays {
  positions: ArrayLike<number>;
  indices: ArrayLike<number>;
  /** A body's skeleton, when the mesh comes without a file that carries one. */
  skeleton?: SkeletonData;
}

/**
 * A mesh: a URL (relative to the page, or to the working directory in Node), the bytes of an
 * .obj, .glb or .gltf file (told apart by content), a Blob or File, or a parsed mesh.
 */
export type MeshSource = string | URL | ArrayBuffer | Uint8Array | Blob | MeshArrays;

/** A JSON side input: a URL, JSON text (starting with `{` or `[`), bytes, a Blob, or the parsed value. */
export type JsonSource = string | URL | ArrayBuffer | Uint8Array | Blob | object;

/** Caps of the drape: it stops at rest, or after this many steps, or after this much time. */
export interface DrapeOptions {
  steps?: number;
  timeMs?: number;
}

/** The core options that ask for the drape (FitGarmentOptions.drape). */
export function drapeCoreOptions(drape: boolean | DrapeOptions | undefined): Record<string, number> {
  if (!drape) return {};
  const o: Record<string, number> = { drape: 1 };
  if (typeof drape === 'object' && drape.steps !== undefined) o.drape_steps = drape.steps;
  if (typeof drape === 'object' && drape.timeMs !== undefined) o.drape_time_ms = drape.timeMs;
  return o;
}

export interface FitGarmentOptions {
  /** The body's skeleton JSON (docs/contracts.md, skeleton JSON), for a body without a rig (an OBJ). */
  bodySkeleton?: JsonSource | SkeletonData;
  /**
   * The garment skeleton S_G (§4.1): a skeleton JSON with the body's joints moved to where the
   * garment has them, 'auto' (placed automatically; the default) or 'body' (a copy of the body's).
   */
  garmentSkeleton?: 'auto' | 'body' | JsonSource | SkeletonData;
  /** Loading regions (§5.1): `{"regions": {name: {"vertices": [...], "t": [...]}}}` or one t per body vertex. */
  regions?: JsonSource | Float64Array;
  /** Girth targets (§5.4): `{"girths": [{"point": [x,y,z], "normal": [x,y,z], "ease_cm": 4}]}`, or parsed targets. */
  ease?: JsonSource | GirthTarget[];
  /** Already fitted garments worn under this one; they become part of the body (§6). */
  under?: MeshSource[];
  /** 'align' stops after global alignment (§4); default 'all'. */
  stages?: 'align' | 'all';
  /** Core options by name, e.g. `{ voxel_size_m: 0.015 }`. */
  coreOptions?: Record<string, number>;
  /**
   * After the fit, let the garment settle under gravity on the body (a physically based drape,
   * intersection-free): `true`, or caps on its steps and its time. The report gets a `drape`
   * section; the result (and a rigged GLB) is the draped garment.
   */
  drape?: boolean | DrapeOptions;
  /** Where the core's .wasm is; default: garment_fit_core.wasm beside the library's files. */
  wasmUrl?: string | URL;
  /** Also return the body mesh as fitted against (metres, posed), e.g. to draw it. */
  includeBody?: boolean;
  /**
   * Also return the fitted garment as a GLB file: rigged on the body's skeleton when the body
   * is a skinned glTF (bound in the fitted pose, so the body's animations drive it).
   */
  glb?: boolean;
  /** Called as loading and each stage of the fit start and end. */
  onProgress?: (progress: FitProgress) => void;
  /** Aborting stops the worker at once; the promise rejects with an AbortError. */
  signal?: AbortSignal;
}

export interface FitProgress {
  stage: FitPhase;
  phase: 'start' | 'end';
  /** Since the worker received the request. */
  ms: number;
}

export interface FitGarmentResult {
  /** The fitted garment: xyz per vertex in metres, in the input's vertex order. */
  positions: Float64Array;
  /** Its triangles (those of the input). */
  indices: Uint32Array;
  /** Timings per stage, counts, metrics (docs/metrics.md), girths, warnings. */
  report: FitReport;
  /** Unit conversions and core warnings, one line each. */
  notes: string[];
  /** With `includeBody`: the body as the fit saw it. */
  body?: MeshData;
  /** With `glb`: the fitted garment as a GLB file. */
  glb?: Uint8Array;
}

/** A fit that failed: bad input (`status` 'invalid_argument'), or the core's status name. */
export class FitGarmentError extends Error {
  constructor(message: string, readonly status: string) {
    super(message);
    this.name = 'FitGarmentError';
  }
}

/** The worker as the caller sees it, the same for a Web Worker and a worker_threads thread. */
export interface FitWorkerPort {
  post(request: FitWorkerRequest): void;
  /** Tells the port where its messages and a crash of the worker go. */
  listen(onMessage: (m: FitWorkerMessage) => void, onCrash: (message: string) => void): void;
  terminate(): void;
}

export interface FitEnvironment {
  startWorker(): FitWorkerPort;
  /** An absolute URL for a string or URL the caller gave. */
  absoluteUrl(url: string | URL): string;
}

/** Fits `garment` onto `body` in a new worker of `env`; see FitGarmentOptions. */
export async function fitGarmentIn(env: FitEnvironment, garment: MeshSource, body: MeshSource, options: FitGarmentOptions = {}): Promise<FitGarmentResult> {
  const { signal } = options;
  signal?.throwIfAborted();
  const request: FitWorkerRequest = {
    garment: await wireMesh(env, garment, 'garment'),
    body: await wireMesh(env, body, 'body'),
    bodySkeleton: options.bodySkeleton === undefined ? undefined : await wireSkeleton(env, options.bodySkeleton, 'body skeleton'),
    garmentSkeleton: options.garmentSkeleton === 'auto' || options.garmentSkeleton === 'body' || options.garmentSkeleton === undefined
      ? options.garmentSkeleton ?? 'auto'
      : await wireSkeleton(env, options.garmentSkeleton, 'garment skeleton'),
    regions: options.regions === undefined ? undefined
      : options.regions instanceof Float64Array ? { kind: 'values', t: options.regions, name: 'regions' }
      : await wireJson(env, options.regions, 'regions'),
    ease: options.ease === undefined ? undefined
      : Array.isArray(options.ease) && options.ease.every(isGirthTarget) ? { kind: 'girths', girths: options.ease, name: 'ease' }
      : await wireJson(env, options.ease, 'ease'),
    under: await Promise.all((options.under ?? []).map((u, i) => wireMesh(env, u, `under layer ${i + 1}`))),
    stages: options.stages ?? 'all',
    coreOptions: { ...(options.coreOptions ?? {}), ...drapeCoreOptions(options.drape) },
    wasmUrl: options.wasmUrl === undefined ? undefined : env.absoluteUrl(options.wasmUrl),
    includeBody: options.includeBody ?? false,
    glb: options.glb ?? false,
  };
  signal?.throwIfAborted();

  const worker = env.startWorker();
  return new Promise<FitGarmentResult>((resolve, reject) => {
    const finish = () => {
      worker.terminate();
      signal?.removeEventListener('abort', abort);
    };
    const abort = () => {
      finish();
      reject(signal?.reason ?? new DOMException('The fit was aborted', 'AbortError'));
    };
    signal?.addEventListener('abort', abort, { once: true });
    worker.listen((m) => {
      if (m.kind === 'progress') {
        options.onProgress?.({ stage: m.stage, phase: m.phase, ms: m.ms });
        return;
      }
      finish();
      if (m.kind === 'done') resolve({ positions: m.positions, indices: m.indices, report: m.report, notes: m.notes, ...(m.body ? { body: m.body } : {}), ...(m.glb ? { glb: m.glb } : {}) });
      else reject(new FitGarmentError(m.message, m.status));
    }, (message) => {
      finish();
      reject(new FitGarmentError(`the fit worker failed: ${message}`, 'internal'));
    });
    worker.post(request);
  });
}

function isGirthTarget(g: unknown): g is GirthTarget {
  return typeof g === 'object' && g !== null && 'plane' in g && 'kind' in g;
}

// The last part of a URL's path names the file in messages (and gives its format).
function fileNameOf(url: string): string {
  try {
    const u = new URL(url);
    return u.protocol === 'blob:' || u.protocol === 'data:' ? '' : decodeURIComponent(u.pathname.split('/').pop() ?? '');
  } catch {
    return '';
  }
}

async function wireFile(env: FitEnvironment, src: string | URL | ArrayBuffer | Uint8Array | Blob, what: string): Promise<WireFile> {
  if (typeof src === 'string' || src instanceof URL) {
    const url = env.absoluteUrl(src);
    const file = fileNameOf(url);
    return { kind: 'url', url, name: file ? `${what} ${file}` : what };
  }
  if (src instanceof Uint8Array) return { kind: 'bytes', bytes: src, name: what };
  if (src instanceof ArrayBuffer) return { kind: 'bytes', bytes: new Uint8Array(src), name: what };
  const file = 'name' in src && typeof src.name === 'string' ? src.name : '';
  return { kind: 'bytes', bytes: new Uint8Array(await src.arrayBuffer()), name: file ? `${what} ${file}` : what };
}

function isFileLike(src: unknown): src is string | URL | ArrayBuffer | Uint8Array | Blob {
  return typeof src === 'string' || src instanceof URL || src instanceof ArrayBuffer || src instanceof Uint8Array
    || (typeof Blob !== 'undefined' && src instanceof Blob);
}

async function wireMesh(env: FitEnvironment, src: MeshSource, what: string): Promise<WireMesh> {
  if (isFileLike(src)) return wireFile(env, src, what);
  const mesh: MeshData = {
    positions: src.positions instanceof Float64Array ? src.positions : Float64Array.from(src.positions),
    indices: src.indices instanceof Uint32Array ? src.indices : Uint32Array.from(src.indices),
  };
  return { kind: 'mesh', mesh, skeleton: src.skeleton, name: what };
}

async function wireJson(env: FitEnvironment, src: JsonSource, what: string): Promise<WireFile> {
  // A string is JSON text when it looks like JSON, else a URL.
  if (typeof src === 'string' && /^\s*[{[]/.test(src)) return { kind: 'text', text: src, name: what };
  if (isFileLike(src)) return wireFile(env, src, what);
  return { kind: 'text', text: JSON.stringify(src), name: what };
}

async function wireSkeleton(env: FitEnvironment, src: JsonSource | SkeletonData, what: string) {
  if (isSkeletonData(src)) return { kind: 'skeleton' as const, skeleton: src, name: what };
  return wireJson(env, src, what);
}

function isSkeletonData(s: unknown): s is SkeletonData {
  return typeof s === 'object' && s !== null && (s as SkeletonData).parents instanceof Int32Array && (s as SkeletonData).heads instanceof Float64Array;
}
