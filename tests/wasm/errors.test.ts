// Bad input through the wrapper gives a CoreError with a code and a clear message, and the
// module keeps working afterwards.
import { beforeAll, describe, expect, it } from 'vitest';
import { CoreError, type GarmentFitCore } from '../../web/src/core/core';
import { loadCoreNode } from '../../web/src/core/node';
import { cylinderBody, cylinderGarment, spineSkeleton } from './fixtures';

let core: GarmentFitCore;
beforeAll(async () => {
  core = await loadCoreNode();
});

function expectCoreError(f: () => void, status: string, message: RegExp) {
  try {
    f();
  } catch (e) {
    expect(e).toBeInstanceOf(CoreError);
    expect((e as CoreError).status).toBe(status);
    expect((e as CoreError).message).toMatch(message);
    return;
  }
  throw new Error('expected a CoreError');
}

describe('boundary errors', () => {
  it('rejects NaN coordinates, indices out of range and zero-area meshes', () => {
    const s = core.createSession();
    const g = cylinderGarment(() => 0.16);
    const nan = Float64Array.from(g.positions);
    nan[7] = NaN;
    expectCoreError(() => s.setGarment({ positions: nan, indices: g.indices }), 'invalid_argument', /NaN/);
    const bad = Uint32Array.from(g.indices);
    bad[5] = 1_000_000;
    expectCoreError(() => s.setGarment({ positions: g.positions, indices: bad }), 'invalid_argument', /vertex 1000000/);
    const flat = { positions: new Float64Array(9), indices: Uint32Array.from([0, 1, 2]) };
    expectCoreError(() => s.setGarment(flat), 'degenerate_input', /zero-area/);
    s.dispose();
  });

  it('refuses a garment far from the body, a skeleton mismatch and a plane that misses', () => {
    const s = core.createSession();
    s.setBody(cylinderBody());
    s.setBodySkeleton(spineSkeleton());
    const g = cylinderGarment(() => 0.16);
    const far = Float64Array.from(g.positions);
    for (let i = 0; i < far.length; i += 3) far[i] += 50;
    s.setGarment({ positions: far, indices: g.indices });
    expectCoreError(() => s.run('align'), 'no_overlap', /does not overlap the body/);
    expectCoreError(() => s.setGarmentSkeleton(new Float64Array(9), new Float64Array(9)), 'invalid_argument', /3 joints.*2/);
    s.setGarment(g);
    s.run('metrics');
    expectCoreError(() => s.girthCurve({ point: [0, 5, 0], normal: [0, 1, 0] }), 'no_overlap', /misses/);
    // Still usable after the errors.
    expect(s.result().length).toBe(g.positions.length);
    s.dispose();
  });

  it('refuses a skeleton whose parents come after their children', () => {
    const s = core.createSession();
    const sk = spineSkeleton();
    expectCoreError(
      () => s.setBodySkeleton({ ...sk, parents: Int32Array.from([1, -1]) }),
      'invalid_argument',
      /parents must come before/,
    );
    s.dispose();
  });

  it('refuses skeleton rotations that are not unit quaternions, or too few of them', () => {
    const s = core.createSession();
    const sk = spineSkeleton();
    const n = sk.parents.length;
    const rotations = new Float64Array(4 * n);
    for (let j = 0; j < n; j++) rotations[4 * j + 3] = 1;
    rotations[3] = 2;
    expectCoreError(() => s.setBodySkeleton({ ...sk, rotations }), 'invalid_argument', /not a unit quaternion/);
    expect(() => s.setBodySkeleton({ ...sk, rotations: new Float64Array(4 * n - 4) })).toThrow(/rotations/);
    rotations[3] = 1;
    s.setBodySkeleton({ ...sk, rotations });   // and the session still takes a good one
    s.dispose();
  });
});
