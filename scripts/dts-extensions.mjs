#!/usr/bin/env node
// Gives the relative imports of emitted declaration files their file extension
// (`from './fit_garment'` -> `from './fit_garment.js'`), as TypeScript's "node16"/"nodenext"
// resolution requires in an ES-module package; "bundler" resolution reads both.
// Usage: node scripts/dts-extensions.mjs DIR
import { existsSync, readdirSync, readFileSync, statSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';

const root = process.argv[2];
if (!root) throw new Error('usage: node scripts/dts-extensions.mjs DIR');

function* files(dir) {
  for (const name of readdirSync(dir)) {
    const p = join(dir, name);
    if (statSync(p).isDirectory()) yield* files(p);
    else if (p.endsWith('.d.ts')) yield p;
  }
}

// `from '...'`, `import('...')` and `import '...'` with a relative specifier.
const SPECIFIER = /(\bfrom\s*|\bimport\s*\(\s*|\bimport\s+)(['"])(\.\.?\/[^'"]*)\2/g;
let changed = 0;
for (const file of files(root)) {
  const text = readFileSync(file, 'utf8');
  const next = text.replace(SPECIFIER, (all, lead, quote, spec) => {
    if (/\.(m?js|cjs|json)$/.test(spec)) return all;
    const base = resolve(dirname(file), spec);
    const target = existsSync(`${base}.d.ts`) ? `${spec}.js` : existsSync(join(base, 'index.d.ts')) ? `${spec}/index.js` : null;
    if (!target) throw new Error(`${file}: cannot resolve ${spec}`);
    return `${lead}${quote}${target}${quote}`;
  });
  if (next !== text) {
    writeFileSync(file, next);
    changed++;
  }
}
console.log(`dts-extensions: ${changed} declaration files given .js imports`);
