// The heat map's distances of the fitted garment to the body: the core's distance field
// (core.ts DistanceField), asked only for the vertices that moved since it last measured them.
// An edit moves most of the garment little, and a distance changes no more than its point
// moves, so a vertex that moved less than `reuse_m` keeps its distance (the error stays below
// reuse_m, far below a colour step of the map).
import type { DistanceField } from '../core/core';

export class HeatDistances {
  /** Where each vertex was when its distance was last measured, and that distance. */
  private measuredAt = new Float64Array(0);
  private measured = new Float32Array(0);

  constructor(private readonly field: DistanceField, readonly cap_m: number, private readonly reuse_m = 1e-4) {}

  /** Signed distances (m, negative inside) of the points to the body, in [-cap_m, cap_m]. */
  of(points: Float64Array): Float32Array {
    const n = points.length / 3;
    if (this.measured.length !== n) {
      this.measuredAt = new Float64Array(3 * n).fill(NaN);
      this.measured = new Float32Array(n);
    }
    const at = this.measuredAt, r2 = this.reuse_m * this.reuse_m;
    const moved: number[] = [];
    for (let i = 0; i < n; i++) {
      const dx = points[3 * i] - at[3 * i], dy = points[3 * i + 1] - at[3 * i + 1], dz = points[3 * i + 2] - at[3 * i + 2];
      // NaN (never measured) fails the test.
      if (!(dx * dx + dy * dy + dz * dz < r2)) moved.push(i);
    }
    const query = new Float64Array(3 * moved.length);
    moved.forEach((v, k) => query.set(points.subarray(3 * v, 3 * v + 3), 3 * k));
    const d = this.field.signedDistances(query, this.cap_m);
    moved.forEach((v, k) => {
      this.measured[v] = d[k];
      at.set(points.subarray(3 * v, 3 * v + 3), 3 * v);
    });
    return this.measured.slice();
  }

  dispose(): void {
    this.field.dispose();
  }
}
