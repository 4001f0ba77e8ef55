// The page's side of the fit worker: promise-per-request, progress callbacks for fits, and
// cancel = terminate + restart with the latest inputs re-sent (the only way to stop a WASM
// call mid-way). Inputs are mirrored here for that restart, so callers must treat the arrays
// they send as immutable; outputs arrive as transferred buffers.
import { GIRTH_CONTROL_POINTS, type EmbeddedSkeleton, type FitReport, type GirthTarget, type Plane, type SkinWeights, type Stage } from '../core/core';
import { GirthCurveSampler } from '../core/girth_sampler';
import type { BindPose } from '../io/gltf';
import type { MeshData, SkeletonData } from '../io/types';
import type { DrapeFrameMessage, FitOutput, FitReplies, FitRequestBody, FitResponse, PreviewOutput } from './protocol';

export type ProgressListener = (stage: Stage, phase: 'start' | 'end', ms: number) => void;

/** A request that was dropped by cancel(). */
export class CancelledError extends Error {
  constructor() {
    super('cancelled');
    this.name = 'CancelledError';
  }
}

/** An error the worker reported (from the core, or a broken input). */
export class WorkerError extends Error {
  constructor(message: string, readonly status: string) {
    super(message);
    this.name = 'WorkerError';
  }
}

interface Pending {
  op: string;
  resolve: (v: unknown) => void;
  reject: (e: Error) => void;
  progress?: ProgressListener;
  frame?: (f: DrapeFrameMessage) => void;
}

// The inputs that define the session, replayed in this order after a restart.
const MIRRORED = ['setBody', 'setGarment', 'setGarmentSkeleton', 'setRegions', 'setGirths'] as const;
type MirroredOp = (typeof MIRRORED)[number];

export class FitClient {
  private worker!: Worker;
  private nextId = 1;
  private pending = new Map<number, Pending>();
  private mirror = new Map<MirroredOp, FitRequestBody>();
  /** Number of worker (re)starts, for the test hook. */
  starts = 0;

  /** `first`: an already started worker to use first (restarts create new ones). */
  constructor(first?: Worker, private readonly createWorker: () => Worker = createFitWorker) {
    this.start(first);
  }

  get busy(): boolean {
    return this.pending.size > 0;
  }

  /** Operations of the requests in flight, oldest first (for the test hook). */
  get inFlight(): string[] {
    return [...this.pending.values()].map((p) => p.op);
  }

  setBody(mesh: MeshData, skeleton: SkeletonData, bindPose?: BindPose): Promise<null> {
    return this.send({ op: 'setBody', mesh, skeleton, ...(bindPose && { bindPose }) });
  }
  setGarment(mesh: MeshData): Promise<null> {
    return this.send({ op: 'setGarment', mesh });
  }
  setGarmentSkeleton(heads: Float64Array, tails: Float64Array): Promise<null> {
    return this.send({ op: 'setGarmentSkeleton', heads, tails });
  }
  async autoSkeleton(): Promise<EmbeddedSkeleton> {
    const s = await this.send({ op: 'autoSkeleton' });
    this.mirror.set('setGarmentSkeleton', { op: 'setGarmentSkeleton', heads: s.heads, tails: s.tails });
    return s;
  }
  async embedSkeleton(heads: Float64Array, tails: Float64Array, view: [number, number, number]): Promise<EmbeddedSkeleton> {
    const s = await this.send({ op: 'embedSkeleton', heads, tails, view });
    this.mirror.set('setGarmentSkeleton', { op: 'setGarmentSkeleton', heads: s.heads, tails: s.tails });
    return s;
  }
  garmentSkeleton(): Promise<EmbeddedSkeleton> {
    return this.send({ op: 'garmentSkeleton' });
  }
  setRegions(t: Float64Array | null): Promise<null> {
    return this.send({ op: 'setRegions', t });
  }
  regions(): Promise<Float64Array> {
    return this.send({ op: 'regions' });
  }
  setGirths(girths: GirthTarget[]): Promise<null> {
    return this.send({ op: 'setGirths', girths });
  }
  girthCurve(plane: Plane) {
    return this.send({ op: 'girthCurve', plane });
  }
  fit(stage: Stage = 'metrics', progress?: ProgressListener): Promise<FitOutput> {
    return this.send({ op: 'fit', stage }, progress);
  }
  /** Runs the stages up to `stage` that are not up to date; no result comes back. */
  run(stage: Stage): Promise<null> {
    return this.send({ op: 'run', stage });
  }
  /** Runs the metrics stage on the last fit; resolves to the report with them. */
  metrics(progress?: ProgressListener): Promise<FitReport> {
    return this.send({ op: 'metrics' }, progress);
  }

  /**
   * A joint drag's preview of the garment on the dragged skeleton (protocol.ts 'preview'). Not
   * mirrored: the release's embedSkeleton (or a cancelled drag's setGarmentSkeleton) follows.
   */
  preview(heads: Float64Array, tails: Float64Array, view: [number, number, number], complete: boolean, heat: boolean): Promise<PreviewOutput> {
    return this.send({ op: 'preview', heads, tails, view, complete, heat });
  }

  /** Skin weights of the last fit from the body's, to rig it on the body's skeleton. */
  skinWeights(body: SkinWeights): Promise<SkinWeights> {
    return this.send({ op: 'skinWeights', body });
  }

  /**
   * Drapes the last fit live (worker/drape_stream.ts): `frame` gets the garment about every
   * `frameMs`; resolves to the kept drape (now the session's result), or null once
   * cancelDrape() stopped it. `started` gets the request's id, for cancelDrape().
   */
  drape(frame: (f: DrapeFrameMessage) => void, frameMs: number, started?: (id: number) => void): Promise<FitOutput | null> {
    const id = this.nextId;
    const reply = this.post({ op: 'drape', frameMs }, undefined, frame) as Promise<FitOutput | null>;
    started?.(id);
    return reply;
  }
  /** Stops the drape request `id`: it resolves to null, and the fit is the result again. */
  cancelDrape(id: number): Promise<null> {
    return this.send({ op: 'drapeCancel', drape: id });
  }
  /** Drops a kept drape: the session's result is the fit again. */
  discardDrape(): Promise<null> {
    return this.send({ op: 'drapeDiscard' });
  }

  /** Girth curves as the core evaluates them, at `samples` points (core/girth_sampler.ts). */
  async girthCurveSampler(samples: number): Promise<GirthCurveSampler> {
    const weights = await this.send({ op: 'girthCurveWeights', controlPoints: GIRTH_CONTROL_POINTS, samples });
    return new GirthCurveSampler(GIRTH_CONTROL_POINTS, samples, weights);
  }

  /** Drops every request in flight (they reject with CancelledError) and restarts the worker. */
  cancel(): void {
    this.worker.terminate();
    const dropped = [...this.pending.values()];
    this.pending.clear();
    for (const p of dropped) p.reject(new CancelledError());
    this.start();
    for (const op of MIRRORED) {
      const body = this.mirror.get(op);
      if (body) this.post(body).catch(() => undefined);
    }
  }

  dispose(): void {
    this.worker.terminate();
    for (const p of this.pending.values()) p.reject(new CancelledError());
    this.pending.clear();
  }

  private send<B extends FitRequestBody>(body: B, progress?: ProgressListener): Promise<FitReplies[B['op']]> {
    if ((MIRRORED as readonly string[]).includes(body.op)) this.mirror.set(body.op as MirroredOp, body);
    return this.post(body, progress) as Promise<FitReplies[B['op']]>;
  }

  private post(body: FitRequestBody, progress?: ProgressListener, frame?: (f: DrapeFrameMessage) => void): Promise<unknown> {
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { op: body.op, resolve, reject, progress, frame });
      // Inputs are cloned, not transferred: the mirror keeps them for a restart.
      this.worker.postMessage({ ...body, id });
    });
  }

  private start(worker?: Worker): void {
    this.worker = worker ?? this.createWorker();
    this.starts++;
    this.worker.onmessage = (e: MessageEvent<FitResponse>) => this.receive(e.data);
    this.worker.onerror = (e: ErrorEvent) => {
      e.preventDefault();
      const dropped = [...this.pending.values()];
      this.pending.clear();
      for (const p of dropped) p.reject(new WorkerError(`the fit worker failed: ${e.message || 'it could not start'}`, 'internal'));
    };
  }

  private receive(r: FitResponse): void {
    const p = this.pending.get(r.id);
    if (!p) return;
    if (r.kind === 'progress') {
      p.progress?.(r.stage, r.phase, r.ms);
      return;
    }
    if (r.kind === 'frame') {
      p.frame?.(r.frame);
      return;
    }
    this.pending.delete(r.id);
    if (r.kind === 'ok') p.resolve(r.value);
    else p.reject(new WorkerError(r.message, r.status));
  }
}

/** Starts a fit worker: it begins loading the WASM core at once. */
export function createFitWorker(): Worker {
  return new Worker(new URL('./fit.worker.ts', import.meta.url), { type: 'module' });
}
