// `garment-fit skeleton --garment G --body B --out S.json`: the garment's own skeleton, found
// automatically (the body's joints placed in the garment) and written as skeleton JSON that
// `--garment-skeleton` reads, each joint with its confidence, so that a catalogue stores it
// once per product.
import { basename } from 'node:path';
import { loadCoreNode } from '../core/node';
import { parseSkeletonJson, skeletonToJson } from '../io/skeleton';
import { InputError } from '../io/types';
import { fitMeshes } from '../lib/fit_meshes';
import { one, parseArgs, UsageError } from './args';
import { loadGarmentFile, loadMeshFile, readFileChecked, writeAtomic } from './fit_job';

export async function skeletonCommand(argv: string[], log: (line: string) => void): Promise<void> {
  const args = parseArgs(argv, ['garment', 'body', 'body-skeleton', 'out'], []);
  const garmentPath = one(args, 'garment'), bodyPath = one(args, 'body'), out = one(args, 'out');
  if (!garmentPath) throw new UsageError('--garment is required');
  if (!bodyPath) throw new UsageError('--body is required');
  if (!out) throw new UsageError('--out is required');
  if (!out.toLowerCase().endsWith('.json')) throw new UsageError(`--out ${out}: expected a .json file`);
  const body = loadMeshFile(bodyPath, 'body');
  const skeletonPath = one(args, 'body-skeleton');
  const bodySkeleton = skeletonPath
    ? parseSkeletonJson(new TextDecoder().decode(readFileChecked(skeletonPath, 'body skeleton')), `body skeleton ${basename(skeletonPath)}`)
    : body.skeleton;
  if (!bodySkeleton) throw new InputError(`body ${basename(bodyPath)} has no skeleton: give --body-skeleton S.json or a rigged glTF body`);
  const garment = await loadGarmentFile(garmentPath);
  for (const note of garment.notes) log(`note: ${note}`);
  const fit = fitMeshes(await loadCoreNode(), {
    body: { mesh: body.mesh, name: `body ${basename(bodyPath)}` },
    bodySkeleton,
    garment: { mesh: garment.mesh, name: `garment ${basename(garmentPath)}` },
    garmentSkeleton: 'auto',
    stages: 'skeleton',
    ...(body.bindPose && !skeletonPath && { bodyBindPose: body.bindPose }),
  }, log);
  const found = fit.garmentSkeleton;
  const confidence = found.confidence ?? new Float64Array(found.constrained.length).fill(1);
  const covered = confidence.filter((c) => c >= 0.5).length;
  log(`note: the garment covers ${covered} of ${confidence.length} joints (confidence >= 0.5)`);
  const json = skeletonToJson({ ...bodySkeleton, heads: found.heads, tails: found.tails, rotations: undefined },
    { source: `found by garment-fit in ${basename(garmentPath)} for ${basename(bodyPath)}`, covered_joints: covered }, confidence);
  writeAtomic(out, new TextEncoder().encode(json));
}
