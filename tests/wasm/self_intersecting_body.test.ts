// A body that cuts into itself (an arm posed into the torso): the fit is made against the outer
// surface of the union (no cloth vertex inside, buried skin not counted), but a sleeve round an
// arm fused into the torso cannot leave the torso: the report says so, and only then.
import { beforeAll, describe, expect, it } from 'vitest';
import type { GarmentFitCore } from '../../web/src/core/core';
import { loadCoreNode } from '../../web/src/core/node';
import type { MeshData } from '../../web/src/io/types';
import { cylinderBody, cylinderGarment, line, spineSkeleton, tube } from './fixtures';

let core: GarmentFitCore;
beforeAll(async () => {
  core = await loadCoreNode();
});

function merge(...meshes: MeshData[]): MeshData {
  const positions: number[] = [], indices: number[] = [];
  for (const m of meshes) {
    const base = positions.length / 3;
    positions.push(...m.positions);
    for (const i of m.indices) indices.push(base + i);
  }
  return { positions: Float64Array.from(positions), indices: Uint32Array.from(indices) };
}

// A torso of radius 15 cm with a vertical "arm" of radius 5 cm beside it, its axis `armX` from
// the torso's; a shirt of a torso tube and a sleeve, each 1.5 cm off its part.
function fit(armX: number) {
  const arm = tube({ points: line([armX, 0.3, 0], [armX, 0.9, 0], 25), radius: () => 0.05 }, 24, true);
  const sleeve = tube({ points: line([armX, 0.35, 0], [armX, 0.85, 0], 21), radius: () => 0.065 }, 20, false);
  const session = core.createSession();
  session.setBody(merge(cylinderBody(0.15), arm));
  session.setBodySkeleton(spineSkeleton());
  session.setGarment(merge(cylinderGarment(() => 0.165, 0.35, 0.85), sleeve));
  session.run('metrics');
  const report = session.report();
  session.dispose();
  return report;
}

describe('a body that cuts into itself', () => {
  it('is fitted outside the union, with a warning where the sleeve still crosses the torso', () => {
    const report = fit(0.17);   // the arm 3 cm into the torso
    const m = report.metrics!;
    expect(Math.max(m.garment_inside_body, m.body_poking_through)).toBeLessThanOrEqual(0.005);
    expect(m.body_buried_vertices).toBeGreaterThan(100);   // the skin of each part inside the other
    expect(m.body_crossing_edges).toBeGreaterThan(3);
    expect(report.warnings.join('\n')).toMatch(/the body cuts into itself under the garment \(\d+ of its triangles/);
  });

  it('gets none when its parts stand apart', () => {
    const report = fit(0.3);
    const m = report.metrics!;
    expect(Math.max(m.garment_inside_body, m.body_poking_through)).toBeLessThanOrEqual(0.005);
    expect(m.body_buried_vertices).toBe(0);
    expect(report.warnings.join('\n')).not.toMatch(/cuts into itself/);
  });
});
