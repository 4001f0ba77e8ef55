// "Try the rig": turns one joint of a rigged body, and the fitted garment with it by the skin
// weights a rigged export carries (linear blend skinning, as a viewer of that GLB would show
// it). A look at how the exported garment will move before downloading it; the fit is untouched.
import type { SkinWeights } from '../core/core';
import type { SkeletonData } from '../io/types';

/** Positions of `rest` skinned by per-joint 3x4 matrices (row-major, 12 per joint). */
export function skinPositions(rest: ArrayLike<number>, w: SkinWeights, m: Float64Array, out = new Float64Array(rest.length)): Float64Array {
  for (let v = 0; v < rest.length / 3; v++) {
    const x = rest[3 * v], y = rest[3 * v + 1], z = rest[3 * v + 2];
    let ox = 0, oy = 0, oz = 0, sum = 0;
    for (let k = 0; k < 4; k++) {
      const wt = w.weights[4 * v + k];
      if (!(wt > 0)) continue;
      const a = 12 * w.joints[4 * v + k];
      ox += wt * (m[a] * x + m[a + 1] * y + m[a + 2] * z + m[a + 3]);
      oy += wt * (m[a + 4] * x + m[a + 5] * y + m[a + 6] * z + m[a + 7]);
      oz += wt * (m[a + 8] * x + m[a + 9] * y + m[a + 10] * z + m[a + 11]);
      sum += wt;
    }
    if (sum > 0) { out[3 * v] = ox / sum; out[3 * v + 1] = oy / sum; out[3 * v + 2] = oz / sum; }
    else { out[3 * v] = x; out[3 * v + 1] = y; out[3 * v + 2] = z; }
  }
  return out;
}

/**
 * Per-joint matrices that turn `joint` and every joint below it by `deg` about the view axis
 * (+Z, through the joint's head); the others stay.
 */
export function turnMatrices(s: SkeletonData, joint: number, deg: number): Float64Array {
  const n = s.names.length;
  const m = new Float64Array(12 * n);
  const below = new Uint8Array(n);
  for (let j = 0; j < n; j++) below[j] = j === joint || (s.parents[j] >= 0 && below[s.parents[j]]) ? 1 : 0;
  const c = Math.cos((deg * Math.PI) / 180), sn = Math.sin((deg * Math.PI) / 180);
  const hx = s.heads[3 * joint], hy = s.heads[3 * joint + 1];
  for (let j = 0; j < n; j++) {
    const a = 12 * j;
    if (!below[j]) { m[a] = m[a + 5] = m[a + 10] = 1; continue; }
    // p' = h + R (p - h), R about +Z.
    m.set([c, -sn, 0, hx - c * hx + sn * hy, sn, c, 0, hy - sn * hx - c * hy, 0, 0, 1, 0], a);
  }
  return m;
}
