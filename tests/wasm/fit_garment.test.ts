// The library's fitGarment() in Node: each fit in a worker_threads thread, inputs as a file
// path, OBJ bytes and parsed meshes; the same result as fitting in-process; errors and abort.
import { mkdtempSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { beforeAll, describe, expect, it } from 'vitest';
import { loadCoreNode } from '../../web/src/core/node';
import { writeObj } from '../../web/src/io/obj';
import { skeletonToJson } from '../../web/src/io/skeleton';
import { fitMeshes } from '../../web/src/lib/fit_meshes';
import { FitGarmentError, fitGarment, type FitProgress } from '../../web/src/lib/node';
import { cylinderBody, cylinderGarment, spineSkeleton } from './fixtures';

// A tube that starts 2 cm inside a cylinder body (radius 15 cm, 1 m tall, a 48-gon): the fit
// pushes it out, to at least the body's inscribed radius.
const BODY_R = 0.15, BODY_INNER_R = BODY_R * Math.cos(Math.PI / 48);
const garment = cylinderGarment(() => BODY_R - 0.02);
const body = { ...cylinderBody(BODY_R), skeleton: spineSkeleton() };
const radius = (p: Float64Array, i: number) => Math.hypot(p[3 * i], p[3 * i + 2]);
let dir: string;

beforeAll(() => {
  dir = mkdtempSync(join(tmpdir(), 'gf-lib-'));
  writeFileSync(join(dir, 'tube.obj'), writeObj(garment, 'tube'));
});

describe('fitGarment in worker_threads', () => {
  it('fits a garment file onto a parsed body, with progress, as an in-process fit does', async () => {
    const progress: FitProgress[] = [];
    const r = await fitGarment(join(dir, 'tube.obj'), body, {
      garmentSkeleton: skeletonToJson(spineSkeleton()),
      onProgress: (p) => progress.push(p),
    });
    expect(r.positions.length).toBe(garment.positions.length);
    expect(Array.from(r.indices)).toEqual(Array.from(garment.indices));
    for (let i = 0; i < r.positions.length / 3; i++) {
      expect(radius(garment.positions, i)).toBeLessThan(BODY_INNER_R - 0.015);
      expect(radius(r.positions, i)).toBeGreaterThan(BODY_INNER_R - 0.001);
    }
    expect(r.report.metrics?.garment_inside_body).toBe(0);
    expect(r.report.timings_ms.load_inputs).toBeGreaterThan(0);
    expect(progress.filter((p) => p.phase === 'start').map((p) => p.stage)).toEqual(['load', 'prepare', 'align', 'adjust', 'metrics']);

    // The worker runs the same code as the CLI: the same positions as fitting here.
    const core = await loadCoreNode();
    const direct = fitMeshes(core, {
      body: { mesh: cylinderBody(BODY_R), name: 'body' }, bodySkeleton: spineSkeleton(),
      garment: { mesh: garment, name: 'garment' }, garmentSkeleton: spineSkeleton(),
    }, () => {});
    let maxDiff = 0;
    for (let i = 0; i < r.positions.length; i++) maxDiff = Math.max(maxDiff, Math.abs(r.positions[i] - direct.fitted.positions[i]));
    expect(maxDiff).toBeLessThan(1e-9);
  });

  it('takes OBJ bytes, stops after alignment when asked, and returns the body when asked', async () => {
    const bytes = new TextEncoder().encode(writeObj(garment, 'tube'));
    const r = await fitGarment(bytes.buffer, body, { stages: 'align', includeBody: true });
    expect(r.report.metrics).toBeUndefined();
    expect(r.report.timings_ms.align_solve).toBeGreaterThan(0);
    expect(r.body?.positions.length).toBe(body.positions.length);
  });

  it('rejects a broken garment file with a one-line message naming it', async () => {
    writeFileSync(join(dir, 'broken.obj'), 'v 0 0 0\nv 1 0 0\nf 1 2 7\n');
    const e = await fitGarment(join(dir, 'broken.obj'), body).catch((x: unknown) => x);
    expect(e).toBeInstanceOf(FitGarmentError);
    expect((e as FitGarmentError).status).toBe('invalid_argument');
    expect((e as Error).message).toMatch(/broken\.obj/);
    expect((e as Error).message).not.toMatch(/\n/);
    const missing = await fitGarment(join(dir, 'missing.obj'), body).catch((x: unknown) => x);
    expect((missing as Error).message).toMatch(/missing\.obj/);
  });

  it('rejects a body without a skeleton', async () => {
    const e = await fitGarment(garment, cylinderBody(BODY_R)).catch((x: unknown) => x);
    expect((e as Error).message).toMatch(/no skeleton/);
  });

  it('stops at once when aborted', async () => {
    const controller = new AbortController();
    const t0 = performance.now();
    const p = fitGarment(garment, body, { signal: controller.signal, onProgress: (s) => s.stage === 'prepare' && controller.abort() });
    await expect(p).rejects.toMatchObject({ name: 'AbortError' });
    expect(performance.now() - t0).toBeLessThan(20_000);
  });
});
