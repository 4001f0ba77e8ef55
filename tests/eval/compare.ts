// npx tsx tests/eval/compare.ts A.json B.json [--tolerance 1e-9]
// Compares two eval results (.eval/fit.json from tests/eval/eval.ts) case by case: every
// number of every case (its metrics, the report's counts and metrics, girths, drape), except
// wall-clock times, to a tolerance; every string and flag exactly. Cases are matched by garment
// and body; those in B that A lacks are listed, not failed (B may be a subset: --garments,
// --bodies). Prints the largest absolute difference per metric; exits 1 on any difference
// above the tolerance or a case of B that A lacks.
import { readFileSync } from 'node:fs';

type Json = null | boolean | number | string | Json[] | { [key: string]: Json };

// Wall-clock times: the top-level "ms", the report's timings and any field named *_ms.
export function isTime(path: string): boolean {
  return /(^|\.)ms$|(^|\.)timings_ms(\.|$)|_ms$/.test(path);
}

// Every leaf of a case by its dotted path (array items by index).
export function leaves(value: Json, path = '', out = new Map<string, Json>()): Map<string, Json> {
  if (value !== null && typeof value === 'object') {
    const entries = Array.isArray(value) ? value.map((v, i) => [String(i), v] as const) : Object.entries(value);
    for (const [k, v] of entries) leaves(v, path ? `${path}.${k}` : k, out);
  } else {
    out.set(path, value);
  }
  return out;
}

export interface Comparison {
  cases: number;
  missing: string[];                   // cases of B not in A
  maxDiff: Map<string, number>;        // metric path (with array indices) -> largest |a - b|
  failures: string[];
}

export function compareEvals(a: Json[], b: Json[], tolerance = 1e-9): Comparison {
  const key = (c: Json) => {
    const o = c as Record<string, Json>;
    return `${o.garment} on ${o.body}`;
  };
  const byKey = new Map(a.map((c) => [key(c), c]));
  const result: Comparison = { cases: 0, missing: [], maxDiff: new Map(), failures: [] };
  for (const cb of b) {
    const name = key(cb);
    const ca = byKey.get(name);
    if (!ca) {
      result.missing.push(name);
      continue;
    }
    result.cases++;
    const la = leaves(ca), lb = leaves(cb);
    for (const path of new Set([...la.keys(), ...lb.keys()])) {
      if (isTime(path)) continue;
      const va = la.get(path), vb = lb.get(path);
      if (typeof va === 'number' && typeof vb === 'number') {
        const d = Math.abs(va - vb);
        const metric = path.replace(/\.\d+(\.|$)/g, '[]$1');
        const seen = result.maxDiff.get(metric);
        if (seen === undefined || !(d <= seen)) result.maxDiff.set(metric, Number.isNaN(d) ? Infinity : d);
        if (!(d <= tolerance) && !(Number.isNaN(va) && Number.isNaN(vb)))
          result.failures.push(`${name}: ${path} ${va} vs ${vb}`);
      } else if (JSON.stringify(va) !== JSON.stringify(vb)) {
        result.failures.push(`${name}: ${path} ${JSON.stringify(va)} vs ${JSON.stringify(vb)}`);
      }
    }
  }
  if (result.missing.length) result.failures.push(`cases of B not in A: ${result.missing.join(', ')}`);
  return result;
}

function main() {
  const args = process.argv.slice(2);
  const t = args.indexOf('--tolerance');
  const tolerance = t >= 0 ? Number(args[t + 1]) : 1e-9;
  const files = t >= 0 ? args.filter((_, i) => i !== t && i !== t + 1) : args;
  if (files.length !== 2 || !(tolerance >= 0)) {
    console.error('usage: npx tsx tests/eval/compare.ts A.json B.json [--tolerance 1e-9]');
    process.exit(2);
  }
  const read = (f: string): Json[] => {
    const v = JSON.parse(readFileSync(f, 'utf8')) as Json;
    if (!Array.isArray(v)) throw new Error(`${f}: not an eval result (an array of cases)`);
    return v;
  };
  const r = compareEvals(read(files[0]), read(files[1]), tolerance);
  const worst = [...r.maxDiff].sort((x, y) => y[1] - x[1]);
  console.log(`${r.cases} cases compared, ${r.maxDiff.size} metrics; largest absolute differences:`);
  for (const [metric, d] of worst.slice(0, 12)) console.log(`  ${metric}: ${d}`);
  if (r.failures.length) {
    console.error(`${r.failures.length} difference${r.failures.length > 1 ? 's' : ''} above ${tolerance}:`);
    for (const f of r.failures.slice(0, 50)) console.error(`  ${f}`);
    process.exit(1);
  }
  console.log(`identical within ${tolerance}`);
}

if (process.argv[1] && import.meta.url.endsWith(process.argv[1].replace(/^.*\//, ''))) main();
