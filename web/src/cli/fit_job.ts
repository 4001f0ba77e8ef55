// One fit from files to files, shared by `garment-fit fit` and the batch workers: read and
// check the inputs, run the core, write the outputs atomically.
import { mkdirSync, readFileSync, renameSync, statSync, unlinkSync, writeFileSync } from 'node:fs';
import { basename, dirname, extname } from 'node:path';
import type { FitReport, GirthTarget } from '../core/core';
import { loadCoreNode } from '../core/node';
import { parseEaseJson, parseRegionsJson } from '../io/fit_inputs';
import { readGltf, writeGlb } from '../io/gltf';
import { checkMesh } from '../io/mesh_check';
import { parseObj, writeObj } from '../io/obj';
import { matchSkeletons, parseSkeletonJson } from '../io/skeleton';
import { InputError, type MeshData, type SkeletonData } from '../io/types';
import { UsageError } from './args';
import { normaliseUnits } from './units';

export interface FitJob {
  garment: string;
  body: string;
  out: string;               // .obj or .glb
  bodySkeleton?: string;
  garmentSkeleton?: string;
  autoSkeleton?: boolean;
  regions?: string;
  ease?: string;
  under?: string[];
  stages?: 'align' | 'all';
  voxelSize?: number;
  report?: string;
}

const MESH_EXTENSIONS = ['.obj', '.glb', '.gltf'];
const text = (b: Uint8Array) => new TextDecoder().decode(b);

export function readFileChecked(path: string, what: string): Uint8Array {
  let size: number;
  try {
    size = statSync(path).size;
  } catch {
    throw new InputError(`${what} file ${path} does not exist`);
  }
  if (size === 0) throw new InputError(`${what} file ${path} is empty`);
  return readFileSync(path);
}

export function loadMeshFile(path: string, what: string): { mesh: MeshData; skeleton?: SkeletonData } {
  const ext = extname(path).toLowerCase();
  if (!MESH_EXTENSIONS.includes(ext))
    throw new InputError(`${what} file ${path}: unknown extension '${ext || '(none)'}' (expected .obj, .glb or .gltf)`);
  const bytes = readFileChecked(path, what);
  const name = `${what} ${basename(path)}`;
  if (ext === '.obj') return { mesh: parseObj(bytes, name) };
  const g = readGltf(bytes, name);
  return { mesh: g.mesh, skeleton: g.skeleton };
}

/** Runs one fit; `log` gets the notes and warnings (one line each). */
export async function runFitJob(job: FitJob, log: (line: string) => void): Promise<FitReport> {
  const outExt = extname(job.out).toLowerCase();
  if (outExt !== '.obj' && outExt !== '.glb') throw new UsageError(`--out ${job.out}: unknown extension '${outExt || '(none)'}' (expected .obj or .glb)`);
  if (job.autoSkeleton && job.garmentSkeleton) throw new UsageError('give --garment-skeleton or --auto-skeleton, not both');

  const t0 = performance.now();
  const body = loadMeshFile(job.body, 'body');
  const garment = loadMeshFile(job.garment, 'garment');
  let bodySkeleton = body.skeleton;
  if (job.bodySkeleton)
    bodySkeleton = parseSkeletonJson(text(readFileChecked(job.bodySkeleton, 'body skeleton')), `body skeleton ${basename(job.bodySkeleton)}`);
  if (!bodySkeleton) throw new InputError(`body ${basename(job.body)} has no skeleton: give --body-skeleton S.json or a rigged glTF body`);

  checkMesh(body.mesh, `body ${basename(job.body)}`);
  checkMesh(garment.mesh, `garment ${basename(job.garment)}`);
  // Metres everywhere inside; a garment in other units than the body is converted, with a note.
  const units = normaliseUnits(body.mesh, bodySkeleton, garment.mesh, `body ${basename(job.body)}`, `garment ${basename(job.garment)}`);
  for (const note of units.notes) log(`note: ${note}`);

  let garmentSkeleton: SkeletonData | undefined;
  if (job.garmentSkeleton) {
    garmentSkeleton = parseSkeletonJson(text(readFileChecked(job.garmentSkeleton, 'garment skeleton')), `garment skeleton ${basename(job.garmentSkeleton)}`);
    matchSkeletons(garmentSkeleton, bodySkeleton);
  }
  const underMeshes = (job.under ?? []).map((p) => {
    const m = loadMeshFile(p, 'under layer').mesh;
    checkMesh(m, `under layer ${basename(p)}`);
    return m;
  });
  const regions = job.regions
    ? parseRegionsJson(readFileChecked(job.regions, 'regions'), units.body.positions.length / 3, `regions ${basename(job.regions)}`)
    : null;
  const girths: GirthTarget[] = job.ease ? parseEaseJson(readFileChecked(job.ease, 'ease'), `ease ${basename(job.ease)}`) : [];
  const readMs = performance.now() - t0;

  const core = await loadCoreNode();
  const session = core.createSession();
  try {
    session.setBody(units.body);
    session.setBodySkeleton(bodySkeleton);
    session.setGarment(units.garment);
    if (job.voxelSize !== undefined) session.setOption('voxel_size_m', job.voxelSize);
    for (const u of underMeshes) session.addUnderLayer(u);
    if (regions) session.setRegions(regions);
    if (girths.length) session.setGirths(girths);
    let autoMs = 0;
    if (garmentSkeleton) session.setGarmentSkeleton(garmentSkeleton.heads, garmentSkeleton.tails);
    else if (job.autoSkeleton) {
      const t = performance.now();
      session.autoGarmentSkeleton();
      autoMs = performance.now() - t;
    }
    session.run(job.stages === 'align' ? 'align' : 'metrics');
    const fitted: MeshData = { ...units.garment, positions: session.result() };
    const report = session.report();
    for (const w of report.warnings) log(`warning: ${w}`);
    report.timings_ms.read_inputs = readMs;
    if (autoMs) report.timings_ms.auto_skeleton = autoMs;
    writeAtomic(job.out, outExt === '.obj'
      ? new TextEncoder().encode(writeObj(units.toGarmentUnits(fitted), `fitted by garment-fit from ${basename(job.garment)} onto ${basename(job.body)}`))
      : writeGlb(fitted, { name: basename(job.garment, extname(job.garment)) }));
    if (job.report) writeAtomic(job.report, new TextEncoder().encode(JSON.stringify(report, null, 2) + '\n'));
    return report;
  } finally {
    session.dispose();
  }
}

/** Writes to a temporary file beside the target and renames it: never a half-written output. */
export function writeAtomic(path: string, data: Uint8Array): void {
  mkdirSync(dirname(path), { recursive: true });
  const tmp = `${path}.${process.pid}.${Math.random().toString(36).slice(2)}.partial`;
  try {
    writeFileSync(tmp, data);
    renameSync(tmp, path);
  } catch (e) {
    try { unlinkSync(tmp); } catch { /* already gone */ }
    throw e;
  }
}
