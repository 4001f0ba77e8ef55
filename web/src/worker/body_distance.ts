// Signed distance from garment vertices to the body, for the heat map only (the core's metrics
// are the reference). A bounding volume hierarchy over the body's triangles (median splits,
// leaves of at most 4), searched nearest box first and pruned by the best distance so far,
// never beyond a cap: a vertex farther than that is simply "far" (loose ease). Each vertex
// starts from the triangle closest to it in the previous query (an edit moves the garment
// little), so most boxes are pruned at once. (A uniform grid searched ring by ring cost 3-4x
// as much for the demo: garment vertices a few cm off the body reach three rings of cells.)
// The sign comes from the vertex normals interpolated at the closest point: cheap, and right
// wherever the garment is close enough for the colour to matter.

import { vertexNormals } from '../io/normals';

const LEAF_TRIANGLES = 4;

export class BodyDistanceField {
  private readonly normals: Float32Array;
  /** Per node: min xyz, max xyz. */
  private readonly nodeBox: Float64Array;
  /** Per node: for a leaf, -(first index into `order`) - 1; else the right child (the left is the next node). */
  private readonly nodeNext: Int32Array;
  /** Per node: triangles in a leaf, 0 for an inner node. */
  private readonly nodeCount: Uint8Array;
  private readonly order: Uint32Array;
  private nodes = 0;
  private readonly stack = new Int32Array(128);
  private readonly q = new Float64Array(4);
  /** The closest triangle of each point of the last query (-1: none within the cap). */
  private hints = new Int32Array(0);
  /** Where each point was when its distance was last computed, and that distance. */
  private measuredAt = new Float64Array(0);
  private measured = new Float32Array(0);

  constructor(
    private readonly positions: Float64Array,
    private readonly indices: Uint32Array,
    readonly cap_m = 0.05,
  ) {
    const m = indices.length / 3;
    const centroid = new Float64Array(3 * m);
    const tbox = new Float64Array(6 * m);
    for (let t = 0; t < m; t++) {
      const a = 3 * indices[3 * t], b = 3 * indices[3 * t + 1], c = 3 * indices[3 * t + 2];
      for (let k = 0; k < 3; k++) {
        const pa = positions[a + k], pb = positions[b + k], pc = positions[c + k];
        centroid[3 * t + k] = (pa + pb + pc) / 3;
        tbox[6 * t + k] = Math.min(pa, pb, pc);
        tbox[6 * t + 3 + k] = Math.max(pa, pb, pc);
      }
    }
    this.order = new Uint32Array(m);
    for (let t = 0; t < m; t++) this.order[t] = t;
    // Leaves hold at least 2 triangles (a split of 5 or more leaves 2 or more each side).
    const capacity = Math.max(1, m);
    this.nodeBox = new Float64Array(6 * capacity);
    this.nodeNext = new Int32Array(capacity);
    this.nodeCount = new Uint8Array(capacity);
    if (m) this.build(0, m, centroid, tbox);
    this.normals = vertexNormals({ positions, indices });
  }

  /**
   * Signed distances (m) of points to the body, clamped to ±cap_m (far = +cap_m). Queries of
   * the same number of points start from the previous query's closest triangles, and a point
   * that moved less than `reuse_m` since its distance was computed keeps it (a distance moves
   * no more than its point: the error stays below reuse_m, far below a colour step).
   */
  signedDistances(points: Float64Array, out = new Float32Array(points.length / 3), reuse_m = 1e-4): Float32Array {
    const n = out.length;
    if (this.hints.length !== n) {
      this.hints = new Int32Array(n).fill(-1);
      this.measuredAt = new Float64Array(3 * n).fill(NaN);
      this.measured = new Float32Array(n);
    }
    const at = this.measuredAt, r2 = reuse_m * reuse_m;
    for (let i = 0; i < n; i++) {
      const x = points[3 * i], y = points[3 * i + 1], z = points[3 * i + 2];
      const dx = x - at[3 * i], dy = y - at[3 * i + 1], dz = z - at[3 * i + 2];
      // NaN (never measured) fails the test.
      if (dx * dx + dy * dy + dz * dz < r2) {
        out[i] = this.measured[i];
        continue;
      }
      out[i] = this.measured[i] = this.signedDistance(x, y, z, i);
      at[3 * i] = x; at[3 * i + 1] = y; at[3 * i + 2] = z;
    }
    return out;
  }

  private signedDistance(px: number, py: number, pz: number, point: number): number {
    const q = this.q, B = this.nodeBox, next = this.nodeNext, count = this.nodeCount, stack = this.stack;
    let best = this.cap_m * this.cap_m, bestT = -1, bu = 0, bv = 0, bw = 0;
    const hint = this.hints[point];
    if (hint >= 0) {
      const d2 = this.closestOnTriangle(hint, px, py, pz, q);
      if (d2 < best) { best = d2; bestT = hint; bu = q[1]; bv = q[2]; bw = q[3]; }
    }
    let top = 0;
    if (this.nodes) stack[top++] = 0;
    while (top > 0) {
      const n = stack[--top];
      if (boxDistance2(B, n, px, py, pz) >= best) continue;
      if (count[n]) {
        const first = -next[n] - 1;
        for (let e = first; e < first + count[n]; e++) {
          const t = this.order[e];
          if (t === hint) continue;
          const d2 = this.closestOnTriangle(t, px, py, pz, q);
          if (d2 < best) { best = d2; bestT = t; bu = q[1]; bv = q[2]; bw = q[3]; }
        }
        continue;
      }
      // Nearer child on top, so that it is searched first and prunes the other.
      const l = n + 1, r = next[n];
      const dl = boxDistance2(B, l, px, py, pz), dr = boxDistance2(B, r, px, py, pz);
      if (top + 2 > stack.length) throw new Error('body distance: hierarchy too deep');
      if (dl < dr) {
        if (dr < best) stack[top++] = r;
        if (dl < best) stack[top++] = l;
      } else {
        if (dl < best) stack[top++] = l;
        if (dr < best) stack[top++] = r;
      }
    }
    const d = Math.sqrt(best);
    this.hints[point] = bestT >= 0 && d < this.cap_m ? bestT : -1;
    if (bestT < 0 || d >= this.cap_m) return this.cap_m;
    const I = this.indices, N = this.normals, a = 3 * I[3 * bestT], b = 3 * I[3 * bestT + 1], c = 3 * I[3 * bestT + 2];
    const P = this.positions;
    const cx = bu * P[a] + bv * P[b] + bw * P[c], cy = bu * P[a + 1] + bv * P[b + 1] + bw * P[c + 1], cz = bu * P[a + 2] + bv * P[b + 2] + bw * P[c + 2];
    const gx = bu * N[a] + bv * N[b] + bw * N[c], gy = bu * N[a + 1] + bv * N[b + 1] + bw * N[c + 1], gz = bu * N[a + 2] + bv * N[b + 2] + bw * N[c + 2];
    const side = (px - cx) * gx + (py - cy) * gy + (pz - cz) * gz;
    return side < 0 ? -d : d;
  }

  // Node over order[start, end): a leaf, or the two halves at the median centroid along the
  // longest axis of the centroids' box. Returns the node's index.
  private build(start: number, end: number, centroid: Float64Array, tbox: Float64Array): number {
    const n = this.nodes++;
    const B = this.nodeBox;
    let c0x = Infinity, c0y = Infinity, c0z = Infinity, c1x = -Infinity, c1y = -Infinity, c1z = -Infinity;
    for (let k = 0; k < 3; k++) {
      B[6 * n + k] = Infinity;
      B[6 * n + 3 + k] = -Infinity;
    }
    for (let e = start; e < end; e++) {
      const t = this.order[e];
      for (let k = 0; k < 3; k++) {
        B[6 * n + k] = Math.min(B[6 * n + k], tbox[6 * t + k]);
        B[6 * n + 3 + k] = Math.max(B[6 * n + 3 + k], tbox[6 * t + 3 + k]);
      }
      const x = centroid[3 * t], y = centroid[3 * t + 1], z = centroid[3 * t + 2];
      c0x = Math.min(c0x, x); c0y = Math.min(c0y, y); c0z = Math.min(c0z, z);
      c1x = Math.max(c1x, x); c1y = Math.max(c1y, y); c1z = Math.max(c1z, z);
    }
    if (end - start <= LEAF_TRIANGLES) {
      this.nodeCount[n] = end - start;
      this.nodeNext[n] = -start - 1;
      return n;
    }
    const ex = c1x - c0x, ey = c1y - c0y, ez = c1z - c0z;
    const axis = ex >= ey && ex >= ez ? 0 : ey >= ez ? 1 : 2;
    const mid = (start + end) >> 1;
    selectNth(this.order, start, end - 1, mid, centroid, axis);
    this.build(start, mid, centroid, tbox);
    this.nodeNext[n] = this.build(mid, end, centroid, tbox);
    return n;
  }

  // Squared distance to triangle t; q[1..3] = barycentric weights of the closest point
  // (Ericson, Real-Time Collision Detection §5.1.5, region tests).
  private closestOnTriangle(t: number, px: number, py: number, pz: number, q: Float64Array): number {
    const P = this.positions, I = this.indices;
    const a = 3 * I[3 * t], b = 3 * I[3 * t + 1], c = 3 * I[3 * t + 2];
    const abx = P[b] - P[a], aby = P[b + 1] - P[a + 1], abz = P[b + 2] - P[a + 2];
    const acx = P[c] - P[a], acy = P[c + 1] - P[a + 1], acz = P[c + 2] - P[a + 2];
    const apx = px - P[a], apy = py - P[a + 1], apz = pz - P[a + 2];
    let u: number, v: number, w: number;
    const d1 = abx * apx + aby * apy + abz * apz, d2 = acx * apx + acy * apy + acz * apz;
    if (d1 <= 0 && d2 <= 0) { u = 1; v = 0; w = 0; } else {
      const bpx = px - P[b], bpy = py - P[b + 1], bpz = pz - P[b + 2];
      const d3 = abx * bpx + aby * bpy + abz * bpz, d4 = acx * bpx + acy * bpy + acz * bpz;
      if (d3 >= 0 && d4 <= d3) { u = 0; v = 1; w = 0; } else {
        const vc = d1 * d4 - d3 * d2;
        if (vc <= 0 && d1 >= 0 && d3 <= 0) { const s = d1 / (d1 - d3); u = 1 - s; v = s; w = 0; } else {
          const cpx = px - P[c], cpy = py - P[c + 1], cpz = pz - P[c + 2];
          const d5 = abx * cpx + aby * cpy + abz * cpz, d6 = acx * cpx + acy * cpy + acz * cpz;
          if (d6 >= 0 && d5 <= d6) { u = 0; v = 0; w = 1; } else {
            const vb = d5 * d2 - d1 * d6;
            if (vb <= 0 && d2 >= 0 && d6 <= 0) { const s = d2 / (d2 - d6); u = 1 - s; v = 0; w = s; } else {
              const va = d3 * d6 - d5 * d4;
              if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
                const s = (d4 - d3) / (d4 - d3 + (d5 - d6)); u = 0; v = 1 - s; w = s;
              } else {
                const den = 1 / (va + vb + vc); v = vb * den; w = vc * den; u = 1 - v - w;
              }
            }
          }
        }
      }
    }
    q[1] = u; q[2] = v; q[3] = w;
    const x = u * P[a] + v * P[b] + w * P[c] - px, y = u * P[a + 1] + v * P[b + 1] + w * P[c + 1] - py, z = u * P[a + 2] + v * P[b + 2] + w * P[c + 2] - pz;
    return x * x + y * y + z * z;
  }
}

function boxDistance2(B: Float64Array, n: number, px: number, py: number, pz: number): number {
  const o = 6 * n;
  const ex = Math.max(B[o] - px, 0, px - B[o + 3]);
  const ey = Math.max(B[o + 1] - py, 0, py - B[o + 4]);
  const ez = Math.max(B[o + 2] - pz, 0, pz - B[o + 5]);
  return ex * ex + ey * ey + ez * ez;
}

// Reorders order[lo..hi] (inclusive) so that order[nth] has the nth smallest centroid along
// `axis`, smaller ones before it and larger after (Hoare's selection).
function selectNth(order: Uint32Array, lo: number, hi: number, nth: number, centroid: Float64Array, axis: number): void {
  while (hi > lo) {
    const pivot = centroid[3 * order[(lo + hi) >> 1] + axis];
    let i = lo, j = hi;
    while (i <= j) {
      while (centroid[3 * order[i] + axis] < pivot) i++;
      while (centroid[3 * order[j] + axis] > pivot) j--;
      if (i <= j) {
        const t = order[i]; order[i] = order[j]; order[j] = t;
        i++; j--;
      }
    }
    if (nth <= j) hi = j;
    else if (nth >= i) lo = i;
    else return;
  }
}
