// The drape after the fit through the real WASM core: the CLI's --drape and the library's
// `drape` option. A tube garment on a cylinder body, carried by a loading region at its top.
import { spawnSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { beforeAll, describe, expect, it } from 'vitest';
import type { FitReport, FitSession, GarmentFitCore } from '../../web/src/core/core';
import { loadCoreNode } from '../../web/src/core/node';
import { parseObj, writeObj } from '../../web/src/io/obj';
import { skeletonToJson } from '../../web/src/io/skeleton';
import { fitGarment } from '../../web/src/lib/node';
import { cylinderBody, cylinderGarment, spineSkeleton } from './fixtures';

const BIN = new URL('../../web/bin/garment-fit.mjs', import.meta.url).pathname;
const body = cylinderBody(0.15);
const garment = cylinderGarment(() => 0.165);
// The band of the body under the garment's top carries it (the cylinder's skeleton has no
// landmarks for default regions).
const band: number[] = [];
for (let i = 0; i < body.positions.length / 3; i++) if (body.positions[3 * i + 1] > 0.7 && body.positions[3 * i + 1] < 0.82) band.push(i);
let dir: string;

function run(...args: string[]) {
  const r = spawnSync(process.execPath, [BIN, ...args], { encoding: 'utf8', timeout: 120_000 });
  return { code: r.status, stderr: r.stderr.trim() };
}

const topY = (p: Float64Array) => {
  let y = -Infinity;
  for (let i = 1; i < p.length; i += 3) y = Math.max(y, p[i]);
  return y;
};

beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'gf-drape-'));
  writeFileSync(join(dir, 'body.obj'), writeObj(body, 'body'));
  writeFileSync(join(dir, 'body.skeleton.json'), skeletonToJson(spineSkeleton()));
  writeFileSync(join(dir, 'garment.obj'), writeObj(garment, 'garment'));
  writeFileSync(join(dir, 'regions.json'), JSON.stringify({ regions: { waist: { vertices: band } } }));
});

const base = () => ['fit', '--body', join(dir, 'body.obj'), '--body-skeleton', join(dir, 'body.skeleton.json'),
  '--garment', join(dir, 'garment.obj'), '--regions', join(dir, 'regions.json')];

describe('garment-fit fit --drape', () => {
  it('drapes the fit: a drape section in the report, no crossings, held at the waist', () => {
    const fitOut = join(dir, 'fit.obj'), drapeOut = join(dir, 'drape.obj'), report = join(dir, 'drape.json');
    expect(run(...base(), '--out', fitOut).code).toBe(0);
    const r = run(...base(), '--drape', '--drape-steps', '120', '--out', drapeOut, '--report', report);
    expect(r.code).toBe(0);
    const rep = JSON.parse(readFileSync(report, 'utf8')) as FitReport;
    const d = rep.drape!;
    expect(d.steps).toBeGreaterThan(0);
    expect(d.steps).toBeLessThanOrEqual(120);
    expect(d.step_cap).toBe(120);
    expect(d.ms).toBeGreaterThan(0);
    expect(d.body_crossing_edges_after).toBe(0);
    expect(d.self_crossing_edges_after).toBe(0);
    expect(d.vertices_inside_after).toBe(0);
    expect(d.metrics_before.garment_inside_body).toBeGreaterThanOrEqual(0);
    expect(rep.metrics!.garment_inside_body).toBe(0);
    expect(rep.timings_ms.drape).toBeGreaterThan(0);
    const fitted = parseObj(readFileSync(fitOut), 'fit'), draped = parseObj(readFileSync(drapeOut), 'drape');
    expect(draped.positions.length).toBe(fitted.positions.length);
    // It moved, and the loading region kept its top where the fit put it (within 1 cm).
    let moved = 0;
    for (let i = 0; i < draped.positions.length; i++) moved = Math.max(moved, Math.abs(draped.positions[i] - fitted.positions[i]));
    expect(moved).toBeGreaterThan(1e-4);
    expect(Math.abs(topY(draped.positions) - topY(fitted.positions))).toBeLessThan(0.01);
  }, 120_000);

  it('refuses --drape-steps without --drape', () => {
    const r = run(...base(), '--drape-steps', '10', '--out', join(dir, 'x.obj'));
    expect(r.code).toBe(2);
    expect(r.stderr).toMatch(/--drape-steps and --drape-time-ms need --drape/);
  });
});

describe('fitGarment({ drape })', () => {
  it('returns the draped garment and its report, within the caps', async () => {
    const regions = new Float64Array(body.positions.length / 3);
    for (const i of band) regions[i] = 1;
    const options = { bodySkeleton: spineSkeleton(), garmentSkeleton: 'body' as const, regions };
    const plain = await fitGarment(garment, body, options);
    const draped = await fitGarment(garment, body, { ...options, drape: { steps: 60 } });
    expect(plain.report.drape).toBeUndefined();
    expect(draped.report.drape!.steps).toBeLessThanOrEqual(60);
    expect(draped.report.drape!.body_crossing_edges_after).toBe(0);
    let diff = 0;
    for (let i = 0; i < plain.positions.length; i++) diff = Math.max(diff, Math.abs(plain.positions[i] - draped.positions[i]));
    expect(diff).toBeGreaterThan(1e-4);
  }, 120_000);
});

describe('the live drape (FitSession.drapeStart/drapeStep/drapeFinish/drapeDiscard)', () => {
  let core: GarmentFitCore;
  beforeAll(async () => {
    core = await loadCoreNode();
  });

  function fitted(): FitSession {
    const s = core.createSession();
    s.setBody(body);
    s.setBodySkeleton(spineSkeleton());
    s.setGarment(garment);
    const regions = new Float64Array(body.positions.length / 3);
    for (const i of band) regions[i] = 1;
    s.setRegions(regions);
    s.autoGarmentSkeleton();
    s.setOption('drape_steps', 40);
    s.run('metrics');
    return s;
  }

  it('steps in slices to the step cap, keeps the drape as the result, and discards it for the fit', () => {
    const s = fitted();
    const fit = s.result();
    expect(() => s.drapeStep(1, 50)).toThrow(/no drape was started/);
    s.drapeStart();
    const first = s.drapeStep(5, 1e6);
    expect(first.steps).toBe(5);
    expect(first.done).toBe(false);
    expect(first.positions.length).toBe(fit.length);
    let last = first;
    for (let i = 0; i < 20 && !last.done; i++) last = s.drapeStep(10, 1e6);
    expect(last.done).toBe(true);
    expect(last.steps).toBeLessThanOrEqual(40);
    expect(last.maxStep_ms).toBeGreaterThan(0);
    // The session's result is still the fit until the drape is kept.
    expect(s.result()).toEqual(fit);
    s.drapeFinish();
    const kept = s.result();
    expect(kept).toEqual(last.positions);
    expect(s.report().drape!.steps).toBe(last.steps);
    s.run('metrics');
    expect(s.report().metrics!.body_crossing_edges).toBe(0);
    s.drapeDiscard();
    expect(s.result()).toEqual(fit);
    expect(s.report().drape).toBeUndefined();
    s.dispose();
  }, 120_000);

  it('stops a slice at its time limit, refuses bad slices, and an edit drops the drape', () => {
    const s = fitted();
    s.drapeStart();
    expect(s.drapeStep(1000, 1e-3).steps).toBe(1);   // one step always, then the time is up
    expect(() => s.drapeStep(0, 50)).toThrow(/at least one step/);
    expect(() => s.drapeStep(1, Number.NaN)).toThrow(/positive time/);
    s.setRegions(null);
    expect(() => s.drapeStep(1, 50)).toThrow(/no drape was started/);
    s.dispose();
  }, 120_000);
});
