// The worker's side of fitGarment(), the same in a Web Worker and in a worker_threads thread:
// fetch and parse the inputs, fit them (fit_meshes.ts), answer with typed arrays as transfers.
// The environment supplies the two things that differ: how the core loads and how bytes are read.
import type { GarmentFitCore } from '../core/core';
import { parseRegionsJson } from '../io/fit_inputs';
import { parseEaseJson } from './ease_json';
import { gltfExternalUris, type BindPose, type BodySkin } from '../io/gltf';
import { readMesh, withMeshExtension } from '../io/read_mesh';
import { garmentFromMesh, garmentResources, readGarmentDocument, type GarmentDocument } from '../io/garment_document';
import { parseSkeletonJson } from '../io/skeleton';
import { InputError, type FileInput, type MeshData, type SkeletonData } from '../io/types';
import { errorReply } from '../core/run_stages';
import { fitMeshes, fittedGlb, type NamedMesh } from './fit_meshes';
import type { FitWorkerMessage, FitWorkerRequest, WireFile, WireMesh } from './protocol';

export interface FitHostEnvironment {
  loadCore(wasmUrl: string | undefined): Promise<GarmentFitCore>;
  /** The bytes at an absolute URL; throws InputError when they cannot be read. */
  readBytes(url: string): Promise<Uint8Array>;
}

type Post = (message: FitWorkerMessage, transfer: ArrayBuffer[]) => void;

/** Runs one request and posts progress, then exactly one `done` or `error`. */
export async function hostFitRequest(req: FitWorkerRequest, env: FitHostEnvironment, post: Post): Promise<void> {
  const t0 = performance.now();
  const progress = (stage: Extract<FitWorkerMessage, { kind: 'progress' }>['stage'], phase: 'start' | 'end') =>
    post({ kind: 'progress', stage, phase, ms: performance.now() - t0 }, []);
  try {
    progress('load', 'start');
    // The core compiles while the files download.
    const [core, body, garment, under, bodySkeleton, garmentSkeleton, regionsFile, girths] = await Promise.all([
      env.loadCore(req.wasmUrl),
      readMeshInput(req.body, env),
      readGarmentInput(req.garment, env),
      Promise.all(req.under.map((u) => readMeshInput(u, env))),
      req.bodySkeleton && readSkeleton(req.bodySkeleton, env),
      typeof req.garmentSkeleton === 'string' ? req.garmentSkeleton : readSkeleton(req.garmentSkeleton, env),
      req.regions && (req.regions.kind === 'values' ? req.regions : readFile(req.regions, env)),
      req.ease && (req.ease.kind === 'girths' ? req.ease.girths : readFile(req.ease, env).then((f) => parseEaseJson(f.input, f.name))),
    ]);
    const skeleton = bodySkeleton ?? body.skeleton;
    if (!skeleton) throw new InputError(`${body.name} has no skeleton: give a rigged glTF body or a body skeleton`);
    const bodyVertices = body.mesh.positions.length / 3;
    let regions: Float64Array | null = null;
    if (regionsFile && 'input' in regionsFile) regions = parseRegionsJson(regionsFile.input, bodyVertices, regionsFile.name);
    else if (regionsFile) {
      if (regionsFile.t.length !== bodyVertices) throw new InputError(`${regionsFile.name} has ${regionsFile.t.length} values, the body has ${bodyVertices} vertices`);
      regions = regionsFile.t;
    }
    const loadMs = performance.now() - t0;
    progress('load', 'end');

    const notes: string[] = [];
    // A rig needs the skin's own joints: not with a body skeleton given beside the glTF.
    const rig = req.glb && !bodySkeleton ? body.skin : undefined;
    notes.push(...garment.document.notes.map((n) => `note: ${n}`));
    const fit = fitMeshes(core, {
      body, bodySkeleton: bodySkeleton || undefined, garment: { mesh: garment.document.mesh, name: garment.name }, garmentSkeleton, regions, girths: girths || [], under,
      stages: req.stages, coreOptions: req.coreOptions, ...(rig && { bodySkin: rig.weights }),
    }, (line) => notes.push(line), (stage, phase) => progress(stage, phase));
    const { fitted, report } = fit;
    report.timings_ms.load_inputs = loadMs;
    const positions = fitted.positions, indices = Uint32Array.from(fitted.indices);
    const transfer: ArrayBuffer[] = [positions.buffer as ArrayBuffer, indices.buffer as ArrayBuffer];
    let bodyOut: MeshData | undefined;
    if (req.includeBody) {
      // The body in metres, as the core saw it (fitMeshes converted it in place if needed).
      bodyOut = { positions: Float64Array.from(body.mesh.positions), indices: Uint32Array.from(body.mesh.indices) };
      transfer.push(bodyOut.positions.buffer as ArrayBuffer, bodyOut.indices.buffer as ArrayBuffer);
    }
    report.counts.garment_primitives = garment.document.primitives;
    const glb = req.glb ? await fittedGlb(fit, garment.document, rig?.rig) : undefined;
    if (req.glb && !(rig && fit.skin)) {
      notes.push(`note: the GLB is not rigged: ${bodySkeleton ? 'a body skeleton was given beside the body' : `${body.name} is not a skinned glTF with weights on every vertex`}`);
    }
    if (glb) transfer.push(glb.buffer as ArrayBuffer);
    post({ kind: 'done', positions, indices, body: bodyOut, glb, report, notes }, transfer);
  } catch (e) {
    post({ kind: 'error', ...errorReply(e) }, []);
  }
}

async function readFile(f: WireFile, env: FitHostEnvironment): Promise<{ input: FileInput; name: string }> {
  if (f.kind === 'text') return { input: f.text, name: f.name };
  if (f.kind === 'bytes') return { input: f.bytes, name: f.name };
  return { input: await env.readBytes(f.url), name: f.name };
}

async function readMeshInput(m: WireMesh, env: FitHostEnvironment): Promise<NamedMesh & { skeleton?: SkeletonData; skin?: BodySkin; bindPose?: BindPose }> {
  if (m.kind === 'mesh') return { mesh: m.mesh, skeleton: m.skeleton, name: m.name };
  const { input, name } = await readFile(m, env);
  // A .gltf fetched from a URL brings its buffers from beside it.
  let externalBuffers: Record<string, Uint8Array> | undefined;
  if (m.kind === 'url' && /\.gltf$/i.test(new URL(m.url).pathname)) {
    const uris = gltfExternalUris(input, name);
    const bytes = await Promise.all(uris.map((u) => env.readBytes(new URL(u, m.url).href)));
    externalBuffers = Object.fromEntries(uris.map((u, i) => [u, bytes[i]]));
  }
  const r = readMesh(withMeshExtension(name, input), input, { externalBuffers });
  return { mesh: r.mesh, skeleton: r.skeleton, name, ...(r.skin && { skin: r.skin }), ...(r.bindPose && { bindPose: r.bindPose }) };
}

async function readGarmentInput(m: WireMesh, env: FitHostEnvironment): Promise<{ document: GarmentDocument; name: string }> {
  if (m.kind === 'mesh') return { document: garmentFromMesh(m.mesh, m.name), name: m.name };
  const { input, name } = await readFile(m, env);
  const named = withMeshExtension(name, input);
  // A file fetched from a URL brings what it refers to (buffers, textures, .mtl) from beside it.
  const resources = m.kind === 'url' ? await garmentResources(named, input, (ref) => env.readBytes(new URL(ref, m.url).href)) : {};
  return { document: await readGarmentDocument(named, input, { resources }), name };
}

async function readSkeleton(s: WireFile | { kind: 'skeleton'; skeleton: SkeletonData; name: string }, env: FitHostEnvironment): Promise<SkeletonData> {
  if (s.kind === 'skeleton') return s.skeleton;
  const { input, name } = await readFile(s, env);
  return parseSkeletonJson(typeof input === 'string' ? input : new TextDecoder().decode(input), name);
}

/** Reads a URL with fetch(); a failure names the file and the reason in one line. */
export async function fetchBytes(url: string): Promise<Uint8Array> {
  const name = new URL(url).protocol === 'blob:' ? 'a blob URL' : url;
  let r: Response;
  try {
    r = await fetch(url);
  } catch (e) {
    throw new InputError(`could not load ${name} (${e instanceof Error ? e.message : String(e)})`);
  }
  if (!r.ok) throw new InputError(`could not load ${name} (HTTP ${r.status})`);
  // Servers that answer every unknown path with the site's page (single-page-app fallbacks).
  if (/^text\/html/i.test(r.headers.get('content-type') ?? '')) throw new InputError(`could not load ${name}: the server sent a web page, not the file (is the URL right?)`);
  const bytes = new Uint8Array(await r.arrayBuffer());
  if (bytes.length === 0) throw new InputError(`${name} is empty`);
  return bytes;
}
