// scripts/check-core.mjs (npm run check:core): passes on the repository, and names each break of
// the core's size, layering and contract rules in a copy of it that has them.
import { spawnSync } from 'node:child_process';
import { cpSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';

const ROOT = new URL('../..', import.meta.url).pathname;
const SCRIPT = join(ROOT, 'scripts/check-core.mjs');

function check(root?: string) {
  const r = spawnSync(process.execPath, root ? [SCRIPT, root] : [SCRIPT], { encoding: 'utf8' });
  return { status: r.status, out: r.stdout + r.stderr };
}

describe('check:core', () => {
  const copy = mkdtempSync(join(tmpdir(), 'check-core-'));
  afterAll(() => rmSync(copy, { recursive: true, force: true }));

  it('passes on the repository', () => {
    const r = check();
    expect(r.out).toContain('in order');
    expect(r.status).toBe(0);
  });

  it('lists long functions and files, includes against the layers and contract drift', () => {
    cpSync(join(ROOT, 'wasm-core/src'), join(copy, 'wasm-core/src'), { recursive: true });
    cpSync(join(ROOT, 'web/src/core'), join(copy, 'web/src/core'), {
      recursive: true,
      filter: (p) => !p.includes('/wasm'),
    });
    const body = Array.from({ length: 150 }, (_, i) => `  x += ${i};`).join('\n');
    writeFileSync(join(copy, 'wasm-core/src/long.cpp'),
      `#include "fit.h"\n#include <emscripten/emscripten.h>\nnamespace gf {\nint too_long(int x) {\n${body}\n  return x;\n}\n}  // namespace gf\n`);
    writeFileSync(join(copy, 'wasm-core/src/big.h'), '// filler\n'.repeat(701));
    const core = join(copy, 'web/src/core/core.ts');
    writeFileSync(core, readFileSync(core, 'utf8').replace("'adjust', 'metrics'", "'metrics', 'adjust'"));
    const dts = join(copy, 'web/src/core/garment_fit_core.d.mts');
    writeFileSync(dts, readFileSync(dts, 'utf8')
      .replace('_gf_run(h: number, stage: number): number;', '_gf_run(h: number): number;')
      .replace('  _gf_measured_json(): number;\n', '  _gf_measured_json(): number;\n  _gf_gone(h: number): number;\n'));
    const r = check(copy);
    expect(r.status).toBe(1);
    expect(r.out).toMatch(/long\.cpp:4: function too_long has 153 lines/);
    expect(r.out).toContain('big.h: 701 lines');
    expect(r.out).toContain('long.cpp: includes "fit.h"');
    expect(r.out).toContain('long.cpp: includes <emscripten/emscripten.h>');
    expect(r.out).toMatch(/STAGES is \[prepare,align,metrics,adjust\], the C\+\+ enum Stage is \[prepare,align,adjust,metrics\]/);
    expect(r.out).toContain('_gf_run(1 parameters)');
    expect(r.out).toContain('_gf_gone is declared but boundary.cpp does not export it');
  });
});
