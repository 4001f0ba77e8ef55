// Which size fits, end to end: dresses of sizes S, M, L drafted on made bodies of a women's
// chart, each fitted onto the shopper's made body (recommendSize and `garment-fit sizes`).
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';
import { makeBodySync } from '../../web/src/body_model/node';
import { makeDemoDress } from '../../web/src/demo/dress';
import { writeGlb } from '../../web/src/io/glb_write';
import { recommendSize } from '../../web/src/lib/node';

const CHART: Record<string, { bust: number; waist: number; hips: number }> = {
  S: { bust: 86, waist: 68, hips: 93 }, M: { bust: 92, waist: 74, hips: 99 }, L: { bust: 98, waist: 80, hips: 105 },
};
const dir = mkdtempSync(join(tmpdir(), 'gf-sizes-'));
const files: Record<string, string> = {};
for (const [name, g] of Object.entries(CHART)) {
  const body = makeBodySync({ gender: 0, height_cm: 168, bust_cm: g.bust, waist_cm: g.waist, hips_cm: g.hips });
  const d = makeDemoDress(body.mesh, { rings: 24, segments: 64 });
  files[name] = join(dir, `${name}.glb`);
  writeFileSync(files[name], writeGlb({ positions: d.positions, indices: d.indices }));
}
const garments = (names: string[]) => names.map((name) => ({ name, garment: new Uint8Array(readFileSync(files[name])) }));

describe('which size fits', () => {
  it('gives L to a body between M and L (bust 95 between 92 and 98)', async () => {
    const body = makeBodySync({ gender: 0, height_cm: 168, bust_cm: 95, waist_cm: 77, hips_cm: 102 });
    const t = await recommendSize(garments(['S', 'M', 'L']), body, { chart: CHART });
    console.log(JSON.stringify(t.sizes.map((s) => [s.name, s.girths.bust.ease_cm, s.girths.waist.ease_cm, s.girths.hips.ease_cm])), t.reason);
    expect(t.recommended).toBe('L');
    expect(t.sizes.find((s) => s.name === 'M')!.tight.length).toBeGreaterThan(0);
    expect(t.sizes.find((s) => s.name === 'L')!.metrics?.garment_inside_body).toBeLessThanOrEqual(0.005);
  });
  it('says no size fits, and why, on the command line, for a body far larger than L', () => {
    writeFileSync(join(dir, 'big.json'), JSON.stringify({ gender: 0, height_cm: 168, bust_cm: 124, waist_cm: 108, hips_cm: 130 }));
    writeFileSync(join(dir, 'chart.json'), JSON.stringify({ M: { bust_cm: 92, waist_cm: 74, hips_cm: 99 }, L: { bust_cm: 98, waist_cm: 80, hips_cm: 105 } }));
    const r = spawnSync(process.execPath, [new URL('../../web/bin/garment-fit.mjs', import.meta.url).pathname, 'sizes',
      '--garment', `M=${files.M}`, '--garment', `L=${files.L}`, '--measurements', join(dir, 'big.json'), '--chart', join(dir, 'chart.json'),
      '--report', join(dir, 'sizes.json')], { encoding: 'utf8', timeout: 120_000 });
    expect(r.status, r.stderr).toBe(0);
    expect(r.stdout).toMatch(/no size fits: even the largest size \(L\) is tight at the/);
    const report = JSON.parse(readFileSync(join(dir, 'sizes.json'), 'utf8'));
    expect(report.recommended).toBeNull();
    expect(report.sizes).toHaveLength(2);
  });
});
