// A posed skeleton turned back to its rest pose, where the automatic garment skeleton is made
// (a garment is made at rest). Beside the wrapper that uses it, so that core needs no io code.
import type { SkeletonData } from '../io/types';

/**
 * The skeleton in its rest pose, from a posed one whose `rotations` say how each bone turned
 * from rest (skeleton JSON `rotation`, a glTF skin's bind-to-pose): each bone turned back, each
 * joint placed where it sits in its parent's rest frame; roots stay. Null when the skeleton has
 * no rotations or is at rest already.
 */
export function restPose(skel: SkeletonData): { heads: Float64Array; tails: Float64Array } | null {
  const r = skel.rotations;
  const n = skel.parents.length;
  if (!r || r.length !== 4 * n) return null;
  let posed = false;
  for (let j = 0; j < n && !posed; j++) posed = 1 - Math.abs(r[4 * j + 3]) > 1e-9;
  if (!posed) return null;
  // v turned by the inverse of joint j's rotation (unit quaternion x, y, z, w).
  const unturn = (j: number, v: [number, number, number]): [number, number, number] => {
    const x = -r[4 * j], y = -r[4 * j + 1], z = -r[4 * j + 2], w = r[4 * j + 3];
    const tx = 2 * (y * v[2] - z * v[1]), ty = 2 * (z * v[0] - x * v[2]), tz = 2 * (x * v[1] - y * v[0]);
    return [v[0] + w * tx + (y * tz - z * ty), v[1] + w * ty + (z * tx - x * tz), v[2] + w * tz + (x * ty - y * tx)];
  };
  const at = (a: Float64Array, j: number): [number, number, number] => [a[3 * j], a[3 * j + 1], a[3 * j + 2]];
  const heads = new Float64Array(3 * n), tails = new Float64Array(3 * n);
  for (let j = 0; j < n; j++) {
    const p = skel.parents[j];
    const h = at(skel.heads, j), t = at(skel.tails, j);
    if (p < 0) {
      heads.set(h, 3 * j);
    } else {
      const ph = at(skel.heads, p);
      const off = unturn(p, [h[0] - ph[0], h[1] - ph[1], h[2] - ph[2]]);
      for (let k = 0; k < 3; k++) heads[3 * j + k] = heads[3 * p + k] + off[k];
    }
    const bone = unturn(j, [t[0] - h[0], t[1] - h[1], t[2] - h[2]]);
    for (let k = 0; k < 3; k++) tails[3 * j + k] = heads[3 * j + k] + bone[k];
  }
  return { heads, tails };
}
