// One fit from files to files, shared by `garment-fit fit` and the batch workers: read and
// check the inputs, run the core, write the outputs atomically.
import { copyFileSync, existsSync, mkdirSync, readFileSync, renameSync, statSync, unlinkSync, writeFileSync } from 'node:fs';
import { basename, dirname, extname, join, relative, resolve } from 'node:path';
import type { FitReport, GirthTarget } from '../core/core';
import { loadCoreNode } from '../core/node';
import { parseRegionsJson } from '../io/fit_inputs';
import { parseEaseJson } from '../lib/ease_json';
import { decodeUri, garmentResources, readGarmentDocument, smoothNormals, type GarmentDocument } from '../io/garment_document';
import { replaceObjPositions, writeObj } from '../io/obj';
import { readMesh, type ReadMeshResult } from '../io/read_mesh';
import { parseSkeletonJson } from '../io/skeleton';
import { InputError, type SkeletonData } from '../io/types';
import { fitMeshes, fittedGlb, fittedInBodyUnits, outputUnitsNote } from '../lib/fit_meshes';
import { drapeCoreOptions, type DrapeOptions } from '../lib/fit_garment';
import { UsageError } from './args';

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
  /** A .glb output of a fit on a rigged glTF body is rigged on the body's skeleton unless set. */
  noRig?: boolean;
  /** Drape the fitted garment (and the caps of the drape). */
  drape?: DrapeOptions;
  /** false: leave cloth edges that cross the body between vertices (faster; on by default). */
  edgeContact?: boolean;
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

/** The path names a mesh file by its extension (checked before the file is read). */
function checkMeshExtension(path: string, what: string): void {
  const ext = extname(path).toLowerCase();
  if (!MESH_EXTENSIONS.includes(ext))
    throw new InputError(`${what} file ${path}: unknown extension '${ext || '(none)'}' (expected .obj, .glb or .gltf)`);
}

/** Reads a body or under-layer mesh file with io/read_mesh.ts, the one mesh reader. */
export function loadMeshFile(path: string, what: string): ReadMeshResult {
  checkMeshExtension(path, what);
  return readMesh(`${what} ${basename(path)}`, readFileChecked(path, what));
}

/** The files a garment refers to (buffers, images, .mtl, textures), read from beside it. */
export function garmentResourcesOnDisk(path: string, bytes: Uint8Array): Promise<Record<string, Uint8Array>> {
  return garmentResources(basename(path), bytes, async (ref) => {
    const file = join(dirname(path), decodeUri(ref).replace(/\\/g, '/'));
    return existsSync(file) && statSync(file).isFile() ? readFileSync(file) : undefined;
  });
}

/** Reads a garment file whole (its look kept for the output). */
export async function loadGarmentFile(path: string): Promise<GarmentDocument> {
  checkMeshExtension(path, 'garment');
  const bytes = readFileChecked(path, 'garment');
  return readGarmentDocument(`garment ${basename(path)}`, bytes, { resources: await garmentResourcesOnDisk(path, bytes) });
}

/** Runs one fit; `log` gets the notes and warnings (one line each). */
export async function runFitJob(job: FitJob, log: (line: string) => void): Promise<FitReport> {
  const outExt = extname(job.out).toLowerCase();
  if (outExt !== '.obj' && outExt !== '.glb') throw new UsageError(`--out ${job.out}: unknown extension '${outExt || '(none)'}' (expected .obj or .glb)`);
  if (job.autoSkeleton && job.garmentSkeleton) throw new UsageError('give --garment-skeleton or --auto-skeleton, not both');

  const t0 = performance.now();
  const body = loadMeshFile(job.body, 'body');
  const garment = await loadGarmentFile(job.garment);
  for (const note of garment.notes) log(`note: ${note}`);
  const bodySkeleton = job.bodySkeleton
    ? parseSkeletonJson(text(readFileChecked(job.bodySkeleton, 'body skeleton')), `body skeleton ${basename(job.bodySkeleton)}`)
    : undefined;
  if (!bodySkeleton && !body.skeleton) throw new InputError(`body ${basename(job.body)} has no skeleton: give --body-skeleton S.json or a rigged glTF body`);

  const garmentSkeleton: SkeletonData | 'auto' | 'body' = job.garmentSkeleton
    ? parseSkeletonJson(text(readFileChecked(job.garmentSkeleton, 'garment skeleton')), `garment skeleton ${basename(job.garmentSkeleton)}`)
    : job.autoSkeleton ? 'auto' : 'body';
  const under = (job.under ?? []).map((p) => ({ mesh: loadMeshFile(p, 'under layer').mesh, name: `under layer ${basename(p)}` }));
  const regions = job.regions
    ? parseRegionsJson(readFileChecked(job.regions, 'regions'), body.mesh.positions.length / 3, `regions ${basename(job.regions)}`)
    : null;
  const girths: GirthTarget[] = job.ease ? parseEaseJson(readFileChecked(job.ease, 'ease'), `ease ${basename(job.ease)}`) : [];
  const readMs = performance.now() - t0;
  // A GLB fitted onto a rigged glTF body is rigged on its skeleton, to animate with it.
  const rigged = outExt === '.glb' && !job.noRig && !job.bodySkeleton;
  if (rigged && body.skeleton && !body.skin)
    log(`note: ${basename(job.out)} is not rigged: some vertices of body ${basename(job.body)} have no skin weights`);
  const skin = rigged ? body.skin : undefined;

  const fit = fitMeshes(await loadCoreNode(), {
    body: { mesh: body.mesh, name: `body ${basename(job.body)}`, skeleton: body.skeleton, bindPose: body.bindPose },
    ...(bodySkeleton && { bodySkeleton }),
    garment: { mesh: garment.mesh, name: `garment ${basename(job.garment)}` },
    garmentSkeleton, regions, girths, under,
    stages: job.stages,
    coreOptions: {
      ...(job.voxelSize !== undefined ? { voxel_size_m: job.voxelSize } : {}),
      ...(job.edgeContact === false ? { resolve_edge_contacts: 0 } : {}),
      ...drapeCoreOptions(job.drape),
    },
    ...(skin && { bodySkin: skin.weights }),
  }, log);
  const { fitted, report } = fit;
  report.timings_ms.read_inputs = readMs;
  report.counts.garment_primitives = garment.primitives;
  if (outExt === '.glb') writeAtomic(job.out, await fittedGlb(fit, garment, skin?.rig));
  else {
    // An OBJ goes with the body it was fitted onto: in the body's units (said when not the garment's).
    const positions = fittedInBodyUnits(fit);
    const unitsNote = outputUnitsNote(fit, basename(job.out));
    if (unitsNote) log(unitsNote);
    if (garment.objText !== undefined) {
      // An OBJ garment keeps its file: UVs, groups, materials; its .mtl and textures go along.
      writeAtomic(job.out, new TextEncoder().encode(replaceObjPositions(garment.objText, `garment ${basename(job.garment)}`, positions,
        { normals: smoothNormals({ positions, indices: fitted.indices }) })));
      copyBeside(job.garment, job.out, Object.keys(await garmentResourcesOnDisk(job.garment, readFileSync(job.garment))), log);
    } else {
      log(`note: ${basename(job.out)} holds the geometry only; write a .glb to keep the garment's materials and textures`);
      writeAtomic(job.out, new TextEncoder().encode(writeObj({ ...fitted, positions }, `fitted by garment-fit from ${basename(job.garment)} onto ${basename(job.body)}`)));
    }
  }
  if (job.report) writeAtomic(job.report, new TextEncoder().encode(JSON.stringify(report, null, 2) + '\n'));
  return report;
}

// The files an OBJ refers to, copied beside an output in another folder (never over themselves).
function copyBeside(input: string, output: string, refs: string[], log: (line: string) => void): void {
  const from = dirname(resolve(input)), to = dirname(resolve(output));
  if (from === to) return;
  for (const ref of refs) {
    const rel = decodeUri(ref).replace(/\\/g, '/');
    const src = join(from, rel), dst = join(to, rel);
    if (relative(to, dst).startsWith('..')) { log(`note: ${ref} is outside the garment's folder; not copied`); continue; }
    mkdirSync(dirname(dst), { recursive: true });
    copyFileSync(src, dst);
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
