#!/usr/bin/env node
// What the example shop page loads, gzipped, checked against the budgets of issue 5: the
// component's JavaScript (everything but three.js, worker included) at most 150 kB, the WASM
// core at most 400 kB. Exits 1 when a budget is exceeded. Run after `vite build`.
//
// The page's files are found as a browser finds them: from the HTML, every .js, .css and .wasm
// file that a relative URL in a file already found names (imports, the worker's URL, the core's
// URL), resolved against that file's folder (the build uses base './').
import { existsSync, readFileSync, statSync } from 'node:fs';
import { basename, dirname, join, relative, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { gzipSync } from 'node:zlib';

const BUDGET_KB = { component: 150, wasm: 400 };
const dist = join(dirname(fileURLToPath(import.meta.url)), '..', 'dist');
const page = join(dist, 'examples', 'shop.html');
if (!existsSync(page)) {
  console.error(`sizes: ${relative(process.cwd(), page)} is missing: run vite build first`);
  process.exit(1);
}

const loaded = new Set();
const pending = [page];
while (pending.length) {
  const file = pending.pop();
  if (file.endsWith('.wasm')) continue;
  for (const [url] of readFileSync(file, 'utf8').matchAll(/[\w./-]+\.(?:js|css|wasm)\b/g)) {
    const found = resolve(dirname(file), url);
    if (found.startsWith(dist) && existsSync(found) && statSync(found).isFile() && !loaded.has(found)) {
      loaded.add(found);
      pending.push(found);
    }
  }
}

const gz = (f) => gzipSync(readFileSync(f), { level: 9 }).length / 1000;
const kind = (f) => (f.endsWith('.wasm') ? 'wasm' : f.endsWith('.css') ? 'css' : /^three[-.]/.test(basename(f)) ? 'three' : 'component');
const total = { component: 0, three: 0, wasm: 0, css: 0 };
const rows = [...loaded].sort().map((f) => {
  const k = kind(f), size = gz(f);
  total[k] += size;
  return `  ${relative(dist, f).padEnd(44)} ${(statSync(f).size / 1000).toFixed(1).padStart(8)} kB ${size.toFixed(1).padStart(8)} kB gz  (${k})`;
});

console.log(`What dist/examples/shop.html loads (kB = 1000 bytes):`);
console.log(rows.join('\n'));
console.log(`  component JavaScript without three.js: ${total.component.toFixed(1)} kB gz (budget ${BUDGET_KB.component})`);
console.log(`  three.js: ${total.three.toFixed(1)} kB gz; CSS: ${total.css.toFixed(1)} kB gz`);
console.log(`  WASM core: ${total.wasm.toFixed(1)} kB gz (budget ${BUDGET_KB.wasm})`);

const over = Object.entries(BUDGET_KB).filter(([k, limit]) => total[k] > limit);
if (!total.wasm || !total.component) {
  console.error('sizes: the page loads no WASM or no component script: the walk above missed them');
  process.exit(1);
}
if (over.length) {
  for (const [k, limit] of over) console.error(`sizes: ${k} is ${total[k].toFixed(1)} kB gz, over its budget of ${limit} kB`);
  process.exit(1);
}
