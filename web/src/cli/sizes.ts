// `garment-fit sizes --garment S.glb --garment M.glb ... (--body B.glb | --measurements M.json)
//  [--design-ease-cm N] [--chart C.json] [--loose-cm N] [--report R.json]`: fits each size onto
// the body, prints the ease table (garment girth - body girth at the bust, waist and hips) and
// the recommended size.
import { readFileSync, renameSync, writeFileSync } from 'node:fs';
import { basename, extname } from 'node:path';
import { InputError } from '../io/types';
import { MeasurementError } from '../body_model/make_body';
import { makeBodySync } from '../body_model/node';
import { SIZE_GIRTHS } from '../body_model/sizes';
import { recommendSize } from '../lib/node';
import { parseArgs, one, UsageError } from './args';

export const SIZES_USAGE = `garment-fit sizes --garment [NAME=]S.(glb|obj) --garment [NAME=]M.(glb|obj) ... (--body B.glb | --measurements M.json)
         [--design-ease-cm N] [--chart CHART.json] [--loose-cm N] [--report REPORT.json]`;

function readJson(path: string): unknown {
  try {
    return JSON.parse(readFileSync(path, 'utf8'));
  } catch (e) {
    throw new InputError(`${path}: ${e instanceof Error ? e.message.split('\n')[0] : String(e)}`);
  }
}

export async function sizesCommand(argv: string[], log: (line: string) => void): Promise<void> {
  const args = parseArgs(argv, ['garment', 'body', 'measurements', 'design-ease-cm', 'chart', 'loose-cm', 'report'], []);
  const garments = args.values.get('garment') ?? [];
  if (!garments.length) throw new UsageError('--garment is required (once per size)');
  const bodyPath = one(args, 'body'), mPath = one(args, 'measurements');
  if (!bodyPath === !mPath) throw new UsageError('give one of --body or --measurements');
  const num = (name: string) => {
    const v = one(args, name);
    if (v === undefined) return undefined;
    const x = Number(v);
    if (!Number.isFinite(x)) throw new UsageError(`--${name} ${v} is not a number`);
    return x;
  };
  const ease = num('design-ease-cm'), looseCm = num('loose-cm');
  const chartPath = one(args, 'chart');
  const chart = chartPath ? readJson(chartPath) as Record<string, Record<string, number>> : undefined;
  if (chart) {
    // {"S": {"bust_cm": 86, ...}} or {"S": {"bust": 86}}
    for (const [size, g] of Object.entries(chart)) {
      for (const k of Object.keys(g)) {
        const key = k.replace(/_cm$/, '');
        if (!(SIZE_GIRTHS as readonly string[]).includes(key)) throw new InputError(`${chartPath}: size ${size}: unknown girth '${k}' (bust_cm, waist_cm, hips_cm)`);
        if (key !== k) { g[key] = g[k]; delete g[k]; }
      }
    }
  }
  let body;
  try {
    body = mPath ? makeBodySync(readJson(mPath) as Record<string, number>) : new Uint8Array(readFileSync(bodyPath!));
  } catch (e) {
    if (e instanceof MeasurementError) throw new InputError(`${mPath}: ${e.message}`);
    if ((e as NodeJS.ErrnoException).code === 'ENOENT') throw new InputError(`${bodyPath}: no such file`);
    throw e;
  }
  const sizes = garments.map((g) => {
    const m = /^([^=/\\]+)=(.+)$/.exec(g);
    const path = m ? m[2] : g;
    const name = m ? m[1] : basename(path, extname(path));
    let bytes: Uint8Array;
    try { bytes = new Uint8Array(readFileSync(path)); } catch { throw new InputError(`${path}: no such file`); }
    return { name, garment: bytes };
  });
  const table = await recommendSize(sizes, body, {
    ...(ease !== undefined ? { designEaseCm: { bust: ease, waist: ease, hips: ease } } : {}),
    ...(chart ? { chart } : {}), ...(looseCm !== undefined ? { looseCm } : {}),
  });
  const cell = (r: { ease_cm: number | null; flag: string }) => r.ease_cm === null ? '—' : `${r.ease_cm > 0 ? '+' : ''}${r.ease_cm.toFixed(1)}${r.flag === 'ok' ? '' : ' ' + r.flag}`;
  console.log(`body: bust ${table.body.bust} cm, waist ${table.body.waist} cm, hips ${table.body.hips} cm; ease = garment girth - body girth (cm)`);
  console.log(`| size | ${SIZE_GIRTHS.join(' | ')} |\n|---|${SIZE_GIRTHS.map(() => '---').join('|')}|`);
  for (const s of table.sizes) console.log(`| ${s.name}${s.name === table.recommended ? ' *' : ''} | ${SIZE_GIRTHS.map((g) => cell(s.girths[g])).join(' | ')} |`);
  console.log(table.recommended ? `recommended: ${table.reason}` : table.reason);
  const report = one(args, 'report');
  if (report) {
    const tmp = `${report}.tmp-${process.pid}`;
    writeFileSync(tmp, JSON.stringify(table, null, 1) + '\n');
    renameSync(tmp, report);
  }
  void log;
}
