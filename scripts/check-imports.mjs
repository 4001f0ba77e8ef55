// The import rules of web/src (.dependency-cruiser.cjs: the layers as a DAG, no cycles),
// checked with dependency-cruiser. Also fails when it did not read every .ts file of web/src:
// a parser that reads nothing would break no rule. Usage: node scripts/check-imports.mjs
import { execFileSync } from 'node:child_process';
import { readdirSync, statSync } from 'node:fs';
import { join, relative } from 'node:path';

const ROOT = join(import.meta.dirname, '..');

function tsFiles(dir) {
  const out = [];
  for (const name of readdirSync(dir)) {
    const path = join(dir, name);
    if (statSync(path).isDirectory()) { if (name !== 'wasm') out.push(...tsFiles(path)); }
    else if (name.endsWith('.ts')) out.push(relative(ROOT, path).replace(/\\/g, '/'));
  }
  return out;
}

let json;
try {
  json = execFileSync(join(ROOT, 'node_modules/.bin/depcruise'), ['web/src', '--config', '.dependency-cruiser.cjs', '--output-type', 'json'],
    { cwd: ROOT, encoding: 'utf8', maxBuffer: 64 << 20 });
} catch (e) {
  // depcruise exits non-zero when rules are broken; its JSON is still on stdout.
  if (!e.stdout) throw e;
  json = e.stdout;
}
const result = JSON.parse(json);
const problems = [];
const cruised = new Map(result.modules.map((m) => [m.source, m]));
for (const file of tsFiles(join(ROOT, 'web/src'))) {
  const m = cruised.get(file);
  if (!m) problems.push(`${file}: not read by dependency-cruiser`);
  else if (m.parseError || m.couldNotResolve) problems.push(`${file}: dependency-cruiser could not parse it`);
}
const imports = result.modules.reduce((n, m) => n + m.dependencies.filter((d) => d.resolved.startsWith('web/src/')).length, 0);
if (imports < 200) problems.push(`only ${imports} imports inside web/src found: is the parser reading the TypeScript?`);
for (const v of result.summary.violations) {
  const via = v.cycle ? ` (cycle: ${[v.from, ...v.cycle.map((c) => c.name ?? c)].join(' -> ')})` : ` -> ${v.to}`;
  problems.push(`${v.rule.name}: ${v.from}${via}`);
}
for (const p of problems) console.error(p);
console.log(`check-imports: ${result.modules.length} modules, ${imports} imports inside web/src; ${result.summary.violations.length} rule violations`);
process.exit(problems.length ? 1 : 0);
