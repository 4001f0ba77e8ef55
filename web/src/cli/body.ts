// `garment-fit body --measurements M.json --out me.glb [--report R.json] [--approximate]`:
// a rigged body in the rest pose, made from a shopper's measurements (web/src/body_model).
import { readFileSync, renameSync, writeFileSync } from 'node:fs';
import { InputError } from '../io/types';
import { MeasurementError } from '../body_model/make_body';
import { makeBodySync } from '../body_model/node';
import { parseArgs, one, UsageError } from './args';

export const BODY_USAGE = `garment-fit body --measurements M.json --out BODY.glb [--report REPORT.json] [--approximate]`;

function writeAtomically(path: string, data: Uint8Array | string): void {
  const tmp = `${path}.tmp-${process.pid}`;
  writeFileSync(tmp, data);
  renameSync(tmp, path);
}

export async function bodyCommand(argv: string[], log: (line: string) => void): Promise<void> {
  const args = parseArgs(argv, ['measurements', 'out', 'report'], ['approximate']);
  const mPath = one(args, 'measurements'), out = one(args, 'out'), report = one(args, 'report');
  if (!mPath) throw new UsageError('--measurements is required');
  if (!out) throw new UsageError('--out is required');
  if (!out.toLowerCase().endsWith('.glb')) throw new UsageError(`--out ${out}: the body is written as a .glb`);
  let input: unknown;
  try {
    input = JSON.parse(readFileSync(mPath, 'utf8'));
  } catch (e) {
    throw new InputError(`${mPath}: ${e instanceof Error ? e.message.split('\n')[0] : String(e)}`);
  }
  if (!input || typeof input !== 'object' || Array.isArray(input)) throw new InputError(`${mPath}: expected a JSON object of measurements`);
  let made;
  try {
    made = makeBodySync(input as Record<string, number>, { approximate: args.flags.has('approximate') });
  } catch (e) {
    if (e instanceof MeasurementError) throw new InputError(`${mPath}: ${e.message}`);
    throw e;
  }
  for (const o of made.report.out_of_range) log(`warning: ${o.message}`);
  writeAtomically(out, made.glb);
  if (report) writeAtomically(report, JSON.stringify(made.report, null, 1) + '\n');
  const rows = made.report.measurements.filter((r) => r.target !== undefined)
    .map((r) => `${r.key} ${r.made} (target ${r.target})`).join(', ');
  log(`body made in ${made.report.timings_ms.total.toFixed(0)} ms: ${rows}`);
}
