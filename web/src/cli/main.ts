// garment-fit command line: `garment-fit fit ...` (DESIGN.md "CLI"). Every failure is one line
// on stderr and a non-zero exit; an output file is written whole or not at all.
import { mkdirSync, readFileSync, renameSync, statSync, unlinkSync, writeFileSync } from 'node:fs';
import { dirname, extname, basename } from 'node:path';
import { CoreError, type GirthTarget } from '../core/core';
import { loadCoreNode } from '../core/node';
import { InputError, type MeshData, type SkeletonData } from '../io/types';
import { parseObj, writeObj } from '../io/obj';
import { readGltf, writeGlb } from '../io/gltf';
import { parseSkeletonJson, matchSkeletons } from '../io/skeleton';
import { checkMesh } from '../io/mesh_check';
import { parseRegionsJson, parseEaseJson } from '../io/fit_inputs';
import { normaliseUnits } from './units';
import { parseArgs, one, UsageError } from './args';

const USAGE = `usage: garment-fit fit --garment G.(obj|glb|gltf) --body B.(obj|glb|gltf) [--body-skeleton S.json]
         [--garment-skeleton S.json | --auto-skeleton] [--regions R.json] [--ease E.json]
         [--under FITTED.obj ...] [--stages align|all] [--voxel-size M] --out OUT.(obj|glb) [--report REPORT.json]`;

const MESH_EXTENSIONS = ['.obj', '.glb', '.gltf'];

export async function main(argv: string[]): Promise<number> {
  try {
    if (argv.length === 0 || argv[0] === '--help' || argv[0] === 'help') {
      console.log(USAGE);
      return argv.length === 0 ? 2 : 0;
    }
    if (argv[0] !== 'fit') throw new UsageError(`unknown command '${argv[0]}' (try: garment-fit fit --help)`);
    await fitCommand(argv);
    return 0;
  } catch (e) {
    if (e instanceof UsageError) console.error(`garment-fit: ${e.message}\n${USAGE}`);
    else if (e instanceof InputError || e instanceof CoreError) console.error(`garment-fit: ${e.message}`);
    else console.error(`garment-fit: ${e instanceof Error ? e.message : String(e)}`);
    return e instanceof UsageError ? 2 : 1;
  }
}

interface LoadedMesh {
  mesh: MeshData;
  skeleton?: SkeletonData;
}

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

const text = (b: Uint8Array) => new TextDecoder().decode(b);

export function loadMeshFile(path: string, what: string): LoadedMesh {
  const ext = extname(path).toLowerCase();
  if (!MESH_EXTENSIONS.includes(ext))
    throw new InputError(`${what} file ${path}: unknown extension '${ext || '(none)'}' (expected .obj, .glb or .gltf)`);
  const bytes = readFileChecked(path, what);
  const name = `${what} ${basename(path)}`;
  if (ext === '.obj') return { mesh: parseObj(bytes, name) };
  const g = readGltf(bytes, name);
  return { mesh: g.mesh, skeleton: g.skeleton };
}

async function fitCommand(argv: string[]): Promise<void> {
  const args = parseArgs(
    argv,
    ['garment', 'body', 'body-skeleton', 'garment-skeleton', 'regions', 'ease', 'under', 'out', 'report', 'stages', 'voxel-size'],
    ['auto-skeleton'],
  );
  const garmentPath = one(args, 'garment'), bodyPath = one(args, 'body'), outPath = one(args, 'out');
  if (!garmentPath) throw new UsageError('--garment is required');
  if (!bodyPath) throw new UsageError('--body is required');
  if (!outPath) throw new UsageError('--out is required');
  const outExt = extname(outPath).toLowerCase();
  if (outExt !== '.obj' && outExt !== '.glb') throw new UsageError(`--out ${outPath}: unknown extension '${outExt || '(none)'}' (expected .obj or .glb)`);
  const stages = one(args, 'stages') ?? 'all';
  if (stages !== 'align' && stages !== 'all') throw new UsageError(`--stages ${stages}: expected align or all`);
  if (args.flags.has('auto-skeleton') && args.values.has('garment-skeleton'))
    throw new UsageError('give --garment-skeleton or --auto-skeleton, not both');

  const t0 = performance.now();
  const body = loadMeshFile(bodyPath, 'body');
  const garment = loadMeshFile(garmentPath, 'garment');
  const skeletonPath = one(args, 'body-skeleton');
  let bodySkeleton = body.skeleton;
  if (skeletonPath) bodySkeleton = parseSkeletonJson(text(readFileChecked(skeletonPath, 'body skeleton')), `body skeleton ${basename(skeletonPath)}`);
  if (!bodySkeleton) throw new InputError(`body ${basename(bodyPath)} has no skeleton: give --body-skeleton S.json or a rigged glTF body`);

  checkMesh(body.mesh, `body ${basename(bodyPath)}`);
  checkMesh(garment.mesh, `garment ${basename(garmentPath)}`);
  // Metres everywhere inside; a garment in other units than the body is converted, with a note.
  const units = normaliseUnits(body.mesh, bodySkeleton, garment.mesh, `body ${basename(bodyPath)}`, `garment ${basename(garmentPath)}`);
  for (const note of units.notes) console.error(`garment-fit: note: ${note}`);
  body.mesh = units.body;
  garment.mesh = units.garment;

  let garmentSkeleton: SkeletonData | undefined;
  const gsPath = one(args, 'garment-skeleton');
  if (gsPath) {
    garmentSkeleton = parseSkeletonJson(text(readFileChecked(gsPath, 'garment skeleton')), `garment skeleton ${basename(gsPath)}`);
    matchSkeletons(garmentSkeleton, bodySkeleton);
  }
  const underMeshes = (args.values.get('under') ?? []).map((p) => {
    const m = loadMeshFile(p, 'under layer').mesh;
    checkMesh(m, `under layer ${basename(p)}`);
    return m;
  });
  const regionsPath = one(args, 'regions');
  const regions = regionsPath
    ? parseRegionsJson(readFileChecked(regionsPath, 'regions'), body.mesh.positions.length / 3, `regions ${basename(regionsPath)}`)
    : null;
  const easePath = one(args, 'ease');
  const girths: GirthTarget[] = easePath ? parseEaseJson(readFileChecked(easePath, 'ease'), `ease ${basename(easePath)}`) : [];
  const voxel = one(args, 'voxel-size');
  const readMs = performance.now() - t0;

  const core = await loadCoreNode();
  const session = core.createSession();
  try {
    session.setBody(body.mesh);
    session.setBodySkeleton(bodySkeleton);
    session.setGarment(garment.mesh);
    if (voxel !== undefined) {
      const v = Number(voxel);
      if (!Number.isFinite(v)) throw new UsageError(`--voxel-size ${voxel} is not a number`);
      session.setOption('voxel_size_m', v);
    }
    for (const u of underMeshes) session.addUnderLayer(u);
    if (regions) session.setRegions(regions);
    if (girths.length) session.setGirths(girths);
    let autoMs = 0;
    if (garmentSkeleton) session.setGarmentSkeleton(garmentSkeleton.heads, garmentSkeleton.tails);
    else if (args.flags.has('auto-skeleton')) {
      const t = performance.now();
      session.autoGarmentSkeleton();
      autoMs = performance.now() - t;
    }
    session.run(stages === 'align' ? 'align' : 'metrics');
    const fitted: MeshData = { ...garment.mesh, positions: session.result() };
    const report = session.report();
    for (const w of report.warnings) console.error(`garment-fit: warning: ${w}`);
    report.timings_ms.read_inputs = readMs;
    if (autoMs) report.timings_ms.auto_skeleton = autoMs;
    writeAtomic(outPath, outExt === '.obj'
      ? new TextEncoder().encode(writeObj(units.toGarmentUnits(fitted), `fitted by garment-fit from ${basename(garmentPath)} onto ${basename(bodyPath)}`))
      : writeGlb(fitted, { name: basename(garmentPath, extname(garmentPath)) }));
    const reportPath = one(args, 'report');
    if (reportPath) writeAtomic(reportPath, new TextEncoder().encode(JSON.stringify(report, null, 2) + '\n'));
  } finally {
    session.dispose();
  }
}

/** Writes to a temporary file beside the target and renames it: never a half-written output. */
export function writeAtomic(path: string, data: Uint8Array): void {
  const dir = dirname(path);
  mkdirSync(dir, { recursive: true });
  const tmp = `${path}.${process.pid}.partial`;
  try {
    writeFileSync(tmp, data);
    renameSync(tmp, path);
  } catch (e) {
    try { unlinkSync(tmp); } catch { /* already gone */ }
    throw e;
  }
}
