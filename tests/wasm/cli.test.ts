// The garment-fit CLI as a user runs it: good input fits and writes the outputs; bad input
// gives one clear line on stderr, a non-zero exit and no output file.
import { spawnSync } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { beforeAll, describe, expect, it } from 'vitest';
import { writeObj } from '../../web/src/io/obj';
import { skeletonToJson } from '../../web/src/io/skeleton';
import type { MeshData } from '../../web/src/io/types';
import { cylinderBody, cylinderGarment, spineSkeleton } from './fixtures';

const BIN = new URL('../../web/bin/garment-fit.mjs', import.meta.url).pathname;
let dir: string;

function scaled(m: MeshData, s: number): MeshData {
  return { ...m, positions: m.positions.map((x) => x * s) };
}

function run(...args: string[]) {
  const r = spawnSync(process.execPath, [BIN, ...args], { encoding: 'utf8', timeout: 60_000 });
  return { code: r.status, stderr: r.stderr.trim(), stdout: r.stdout };
}

function file(name: string, content: string | Uint8Array): string {
  const p = join(dir, name);
  writeFileSync(p, content);
  return p;
}

beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'gf-cli-'));
  file('body.obj', writeObj(cylinderBody(), 'body'));
  file('body.skeleton.json', skeletonToJson(spineSkeleton()));
  file('garment.obj', writeObj(cylinderGarment(() => 0.16), 'garment'));
});

const base = () => ['fit', '--body', join(dir, 'body.obj'), '--body-skeleton', join(dir, 'body.skeleton.json')];

describe('garment-fit fit', () => {
  it('fits and writes the OBJ and the report', () => {
    const out = join(dir, 'out.obj'), report = join(dir, 'report.json');
    const r = run(...base(), '--garment', join(dir, 'garment.obj'), '--out', out, '--report', report);
    expect(r.code).toBe(0);
    // The procedural cylinder's skeleton has no shoulders or hips: said, not fatal.
    expect(r.stderr).toMatch(/^garment-fit: warning: no default loading regions/);
    const rep = JSON.parse(readFileSync(report, 'utf8'));
    expect(rep.timings_ms.total).toBeGreaterThan(0);
    expect(rep.counts.garment_vertices).toBe(cylinderGarment(() => 0.16).positions.length / 3);
    expect(rep.metrics.garment_inside_body).toBeLessThanOrEqual(0.005);
    const vLines = readFileSync(out, 'utf8').split('\n').filter((l) => l.startsWith('v '));
    expect(vLines.length).toBe(rep.counts.garment_vertices);
  });

  it('resolves edge contacts unless --no-edge-contact', () => {
    const counts = (...extra: string[]) => {
      const report = join(dir, 'edge.json');
      const r = run(...base(), '--garment', join(dir, 'garment.obj'), '--out', join(dir, 'edge.obj'), '--report', report, ...extra);
      expect(r.code).toBe(0);
      return JSON.parse(readFileSync(report, 'utf8')).counts;
    };
    expect(counts('--no-edge-contact').edge_contact).toBe(0);
    const on = counts();
    expect(on.edge_contact).toBe(1);
    expect(on.edge_crossings_left).toBe(0);
  });

  it('runs global alignment alone with --stages align', () => {
    const out = join(dir, 'aligned.obj'), report = join(dir, 'aligned.json');
    const r = run(...base(), '--garment', join(dir, 'garment.obj'), '--stages', 'align', '--out', out, '--report', report);
    expect(r.code).toBe(0);
    const rep = JSON.parse(readFileSync(report, 'utf8'));
    expect(rep.metrics).toBeUndefined();
    expect(rep.timings_ms.align_solve).toBeGreaterThanOrEqual(0);
  });

  it('converts a garment in centimetres with a one-line note', () => {
    const g = file('garment_cm.obj', writeObj(scaled(cylinderGarment(() => 0.16), 100), 'cm'));
    const out = join(dir, 'cm.obj');
    const r = run(...base(), '--garment', g, '--out', out);
    expect(r.code).toBe(0);
    expect(r.stderr.split('\n').filter((l) => /centimetres/.test(l))).toHaveLength(1);
  });

  it('writes an OBJ garment given in centimetres in the units of the metre body, and says so', () => {
    const cm = scaled(cylinderGarment(() => 0.16), 100);
    const g = file('garment_cm_units.obj', writeObj(cm, 'cm'));
    const outCm = join(dir, 'cm_units.obj'), outM = join(dir, 'm_units.obj');
    const r = run(...base(), '--garment', g, '--out', outCm);
    expect(r.code).toBe(0);
    expect(r.stderr).toMatch(/cm_units\.obj is written in metres, the units of the body it was fitted onto/);
    const m = run(...base(), '--garment', join(dir, 'garment.obj'), '--out', outM);
    expect(m.code).toBe(0);
    expect(m.stderr).not.toMatch(/is written in/); // garment and body both in metres: nothing to say
    const coords = (p: string) => readFileSync(p, 'utf8').split('\n').filter((l) => l.startsWith('v ')).flatMap((l) => l.split(' ').slice(1, 4).map(Number));
    const a = coords(outCm), b = coords(outM);
    // The same fit as the garment in metres, in metres (not 100 times larger).
    expect(a.length).toBe(cm.positions.length);
    expect(Math.max(...a.map(Math.abs))).toBeLessThan(2);
    let maxDiff = 0;
    for (let i = 0; i < a.length; i++) maxDiff = Math.max(maxDiff, Math.abs(a[i] - b[i]));
    expect(maxDiff).toBeLessThan(1e-6);
  });

  const badCases: [string, () => string[], RegExp][] = [
    ['an empty garment file', () => ['--garment', file('empty.obj', '')], /empty/],
    ['a truncated OBJ', () => ['--garment', file('trunc.obj', 'v 0 0 0\nv 1 0 0\nv 0 1\nf 1 2 3\n')], /line 3/],
    ['NaN coordinates', () => ['--garment', file('nan.obj', 'v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n')], /line 2|non-finite|NaN/i],
    ['infinite coordinates', () => ['--garment', file('inf.obj', 'v 0 0 0\nv 1 inf 0\nv 0 1 0\nf 1 2 3\n')], /line 2|non-finite|inf/i],
    ['face indices out of range', () => ['--garment', file('range.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n')], /line 4|range/],
    ['zero-area faces only', () => ['--garment', file('flat.obj', 'v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n')], /zero.area/],
    ['an unknown extension', () => ['--garment', file('garment.stl', 'solid')], /unknown extension/],
    ['a garment 50 m from the body', () => ['--garment', file('far.obj', writeObj({ ...cylinderGarment(() => 0.16), positions: cylinderGarment(() => 0.16).positions.map((x, i) => (i % 3 === 0 ? x + 50 : x)) }, 'far'))], /does not overlap/],
    ['a garment skeleton whose joints differ', () => ['--garment', join(dir, 'garment.obj'), '--garment-skeleton', file('gs.json', skeletonToJson({ ...spineSkeleton(), names: ['a', 'b'] }))], /joint/],
  ];
  for (const [what, extra, message] of badCases) {
    it(`refuses ${what}`, () => {
      const out = join(dir, `bad-${what.replace(/\W+/g, '_')}.obj`);
      const args = extra();
      const r = run(...base(), ...(args.includes('--garment') ? [] : ['--garment', join(dir, 'garment.obj')]), ...args, '--out', out);
      expect(r.code).not.toBe(0);
      expect(r.stderr.split('\n')).toHaveLength(1);
      expect(r.stderr).toMatch(message);
      expect(existsSync(out)).toBe(false);
    });
  }

  const turned = (f: (x: number, y: number, z: number) => number[]) => {
    const b = cylinderBody();
    const p = b.positions.slice();
    for (let i = 0; i < p.length; i += 3) p.set(f(p[i], p[i + 1], p[i + 2]), i);
    return writeObj({ ...b, positions: p }, 'body');
  };
  const badBodies: [string, () => string, RegExp][] = [
    ['a Z-up body with a Y-up skeleton', () => turned((x, y, z) => [x, -z, y]), /the body is Z-up, garment-fit takes \+Y up/],
    ['a body 2 m beside its skeleton', () => turned((x, y, z) => [x + 2, y, z]), /joints lie outside the body/],
  ];
  for (const [what, body, message] of badBodies) {
    it(`refuses ${what}`, () => {
      const out = join(dir, `bad-body-${what.replace(/\W+/g, '_')}.obj`);
      const b = file(`body-${what.replace(/\W+/g, '_')}.obj`, body());
      const r = run('fit', '--body', b, '--body-skeleton', join(dir, 'body.skeleton.json'), '--garment', join(dir, 'garment.obj'), '--out', out);
      expect(r.code).not.toBe(0);
      expect(r.stderr.split('\n')).toHaveLength(1);
      expect(r.stderr).toMatch(message);
      expect(existsSync(out)).toBe(false);
    });
  }

  const badSkeletons: [string, string, RegExp][] = [
    ['not JSON', '{"joints": [', /JSON/],
    ['no joints', '{"units":"m","joints":[]}', /joints/],
    ['a parent out of range', JSON.stringify({ units: 'm', joints: [{ name: 'a', parent: 5, position: [0, 0, 0] }] }), /parent/],
    ['a cycle', JSON.stringify({ units: 'm', joints: [{ name: 'a', parent: 1, position: [0, 0, 0] }, { name: 'b', parent: 0, position: [0, 1, 0] }] }), /parent|cycle/],
  ];
  for (const [what, content, message] of badSkeletons) {
    it(`refuses a body skeleton with ${what}`, () => {
      const out = join(dir, `bad-skel-${what.replace(/\W+/g, '_')}.obj`);
      const sk = file(`skel-${what.replace(/\W+/g, '_')}.json`, content);
      const r = run('fit', '--body', join(dir, 'body.obj'), '--body-skeleton', sk, '--garment', join(dir, 'garment.obj'), '--out', out);
      expect(r.code).not.toBe(0);
      expect(r.stderr.split('\n')).toHaveLength(1);
      expect(r.stderr).toMatch(message);
      expect(existsSync(out)).toBe(false);
    });
  }

  it('refuses a 3M-vertex file within a minute', () => {
    const line = 'v 0.1 0.2 0.3\n';
    const big = file('huge.obj', line.repeat(3_000_000) + 'f 1 2 3\n');
    const out = join(dir, 'huge-out.obj');
    const t0 = Date.now();
    const r = run(...base(), '--garment', big, '--out', out);
    expect(Date.now() - t0).toBeLessThan(60_000);
    expect(r.code).not.toBe(0);
    expect(r.stderr).toMatch(/vertices/);
    expect(existsSync(out)).toBe(false);
  });
});
