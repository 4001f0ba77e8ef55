// Comments point inside the repository: every docs/<name>.md a source file names exists, and
// no file names the design notes that live outside it (DESIGN.md, TOOLCHAIN.md, STYLE.md).
import { describe, expect, it } from 'vitest';
import { existsSync, readdirSync, readFileSync, statSync } from 'node:fs';
import { join, relative } from 'node:path';

const ROOT = join(import.meta.dirname, '../..');
const DIRS = ['wasm-core', 'web/src', 'tests', 'scripts'];

function files(dir: string): string[] {
  const out: string[] = [];
  for (const name of readdirSync(dir)) {
    const path = join(dir, name);
    if (statSync(path).isDirectory()) { if (name !== 'wasm' && name !== 'node_modules') out.push(...files(path)); }
    else if (/\.(ts|mts|mjs|cjs|cpp|h|sh|py)$/.test(name)) out.push(path);
  }
  return out;
}

describe('comments point inside the repository', () => {
  const sources = [...DIRS.flatMap((d) => files(join(ROOT, d))), join(ROOT, 'CMakeLists.txt')];
  it('reads the sources', () => expect(sources.length).toBeGreaterThan(150));
  it('names no design note outside the repository', () => {
    const outside = sources.filter((f) => f !== import.meta.filename && /\b(DESIGN|TOOLCHAIN|STYLE)\.md\b/.test(readFileSync(f, 'utf8')));
    expect(outside.map((f) => relative(ROOT, f))).toEqual([]);
  });
  it('names only docs that exist', () => {
    const missing = new Set<string>();
    for (const f of sources)
      for (const m of readFileSync(f, 'utf8').matchAll(/\bdocs\/([\w-]+\.md)/g))
        if (!existsSync(join(ROOT, 'docs', m[1]))) missing.add(`${relative(ROOT, f)}: docs/${m[1]}`);
    expect([...missing]).toEqual([]);
  });
});
