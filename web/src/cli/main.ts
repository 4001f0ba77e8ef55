// garment-fit command line: `garment-fit fit ...` (docs/contracts.md, CLI) and `garment-fit batch ...`.
// Every failure is one line on stderr and a non-zero exit; outputs are written whole or not at all.
import { CoreError } from '../core/core';
import { InputError } from '../io/types';
import { parseArgs, one, UsageError } from './args';
import { version } from '../version';

const USAGE = `usage: garment-fit fit --garment G.(obj|glb|gltf) --body B.(obj|glb|gltf) [--body-skeleton S.json]
         [--garment-skeleton S.json | --auto-skeleton] [--regions R.json] [--ease E.json]
         [--under FITTED.obj ...] [--stages align|all] [--voxel-size M] [--no-rig] --out OUT.(obj|glb)
         [--report REPORT.json] [--no-edge-contact] [--drape [--drape-steps N] [--drape-time-ms MS]]
       garment-fit batch --garments DIR --bodies DIR --out DIR [--garment-skeleton S.json | --auto-skeleton]
         [--format obj|glb] [--jobs N] [--shard K/N]
       garment-fit skeleton --garment G.(obj|glb|gltf) --body B.(obj|glb|gltf) [--body-skeleton S.json] --out S.json
       garment-fit body --measurements M.json --out BODY.glb [--report REPORT.json] [--approximate]
       garment-fit sizes --garment [NAME=]S.glb --garment [NAME=]M.glb ... (--body B | --measurements M.json) [--chart C.json | --design-ease-cm N]
       garment-fit --version`;

export async function main(argv: string[]): Promise<number> {
  try {
    if (argv.length === 0 || argv[0] === '--help' || argv[0] === 'help') {
      console.log(USAGE);
      return argv.length === 0 ? 2 : 0;
    }
    if (argv[0] === '--version' || argv[0] === '-v') {
      console.log(version);
      return 0;
    }
    if (argv[0] === 'fit') await fitCommand(argv);
    // The commands load the core and the glTF library only when they run: --help and --version
    // answer at once.
    else if (argv[0] === 'batch') await (await import('./batch')).batchCommand(argv);
    else if (argv[0] === 'sizes') await (await import('./sizes')).sizesCommand(argv, (line) => console.error(`garment-fit: ${line}`));
    else if (argv[0] === 'skeleton') await (await import('./skeleton')).skeletonCommand(argv, (line) => console.error(`garment-fit: ${line}`));
    else if (argv[0] === 'body') await (await import('./body')).bodyCommand(argv, (line) => console.error(`garment-fit: ${line}`));
    else throw new UsageError(`unknown command '${argv[0]}' (try: garment-fit fit --help)`);
    return 0;
  } catch (e) {
    if (e instanceof UsageError) console.error(`garment-fit: ${e.message}\n${USAGE}`);
    else if (e instanceof InputError || e instanceof CoreError) console.error(`garment-fit: ${e.message}`);
    else console.error(`garment-fit: ${e instanceof Error ? e.message : String(e)}`);
    return e instanceof UsageError ? 2 : 1;
  }
}

async function fitCommand(argv: string[]): Promise<void> {
  const args = parseArgs(
    argv,
    ['garment', 'body', 'body-skeleton', 'garment-skeleton', 'regions', 'ease', 'under', 'out', 'report', 'stages', 'voxel-size',
      'drape-steps', 'drape-time-ms'],
    ['auto-skeleton', 'no-rig', 'drape', 'no-edge-contact'],
  );
  const garment = one(args, 'garment'), body = one(args, 'body'), out = one(args, 'out');
  if (!garment) throw new UsageError('--garment is required');
  if (!body) throw new UsageError('--body is required');
  if (!out) throw new UsageError('--out is required');
  const stages = one(args, 'stages') ?? 'all';
  if (stages !== 'align' && stages !== 'all') throw new UsageError(`--stages ${stages}: expected align or all`);
  const voxel = one(args, 'voxel-size');
  const voxelSize = voxel === undefined ? undefined : Number(voxel);
  if (voxelSize !== undefined && !Number.isFinite(voxelSize)) throw new UsageError(`--voxel-size ${voxel} is not a number`);
  const drapeSteps = positiveNumber(one(args, 'drape-steps'), 'drape-steps');
  const drapeTimeMs = positiveNumber(one(args, 'drape-time-ms'), 'drape-time-ms');
  if ((drapeSteps !== undefined || drapeTimeMs !== undefined) && !args.flags.has('drape'))
    throw new UsageError('--drape-steps and --drape-time-ms need --drape');
  const { runFitJob } = await import('./fit_job');
  await runFitJob({
    garment, body, out, stages, voxelSize,
    bodySkeleton: one(args, 'body-skeleton'),
    garmentSkeleton: one(args, 'garment-skeleton'),
    autoSkeleton: args.flags.has('auto-skeleton'),
    regions: one(args, 'regions'),
    ease: one(args, 'ease'),
    under: args.values.get('under') ?? [],
    report: one(args, 'report'),
    noRig: args.flags.has('no-rig'),
    edgeContact: !args.flags.has('no-edge-contact'),
    drape: args.flags.has('drape') ? { steps: drapeSteps, timeMs: drapeTimeMs } : undefined,
  }, (line) => console.error(`garment-fit: ${line}`));
}

function positiveNumber(v: string | undefined, name: string): number | undefined {
  if (v === undefined) return undefined;
  const n = Number(v);
  if (!Number.isFinite(n) || n <= 0) throw new UsageError(`--${name} ${v}: expected a positive number`);
  return n;
}
