// `garment-fit body`: a rigged GLB and a report from a measurements file; bad input is one line
// on stderr, a non-zero exit and no output file.
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { describe, expect, it } from 'vitest';

const BIN = new URL('../../web/bin/garment-fit.mjs', import.meta.url).pathname;
const run = (args: string[]) => spawnSync(process.execPath, [BIN, ...args], { encoding: 'utf8', timeout: 60_000 });

describe('garment-fit body', () => {
  const dir = mkdtempSync(join(tmpdir(), 'gf-body-'));
  it('writes the body and a report of every measurement next to its target', () => {
    writeFileSync(join(dir, 'm.json'), JSON.stringify({ gender: 0, height_cm: 168, bust_cm: 92, waist_cm: 74, hips_cm: 100 }));
    const r = run(['body', '--measurements', join(dir, 'm.json'), '--out', join(dir, 'me.glb'), '--report', join(dir, 'r.json')]);
    expect(r.status, r.stderr).toBe(0);
    expect(readFileSync(join(dir, 'me.glb')).subarray(0, 4).toString()).toBe('glTF');
    const report = JSON.parse(readFileSync(join(dir, 'r.json'), 'utf8'));
    expect(report.measurements.map((m: { key: string }) => m.key)).toEqual(
      ['height', 'weight', 'bust', 'underbust', 'waist', 'hips', 'inseam', 'shoulder', 'arm', 'neck', 'thigh', 'upper_arm']);
    const waist = report.measurements.find((m: { key: string }) => m.key === 'waist');
    expect(waist.target).toBe(74);
    expect(Math.abs(waist.made - 74)).toBeLessThanOrEqual(1);
    expect(report.density_kg_m3).toBeGreaterThan(900);
  });
  it('names a measurement out of range in one line, exits non-zero, leaves no file', () => {
    writeFileSync(join(dir, 'bad.json'), JSON.stringify({ height_cm: 250 }));
    const r = run(['body', '--measurements', join(dir, 'bad.json'), '--out', join(dir, 'bad.glb')]);
    expect(r.status).not.toBe(0);
    expect(r.stderr.trim().split('\n')).toHaveLength(1);
    expect(r.stderr).toMatch(/height_cm 250/);
    expect(existsSync(join(dir, 'bad.glb'))).toBe(false);
  });
});
