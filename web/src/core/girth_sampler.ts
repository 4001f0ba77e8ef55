// A girth curve (the core's closed cubic B-spline, wasm-core/src/girth.h) as the page draws and
// measures it: points at fixed parameters, each a weighted sum of the control points, by the
// weights the core computed for them (gf_girth_curve_weights). The page then follows a dragged
// control point at once, with no curve evaluation of its own and no round trip to the worker.

export class GirthCurveSampler {
  /** `weights[s * controlPoints + k]`: weight of control point k at sample s. */
  constructor(readonly controlPoints: number, readonly samples: number, readonly weights: Float64Array) {
    if (weights.length !== controlPoints * samples) throw new Error(`girth curve weights: expected ${controlPoints * samples} values, got ${weights.length}`);
  }

  /** The curve's points at the samples (xyz each, 3 * samples values) into `out`. */
  points<T extends Float32Array>(control: ArrayLike<number>, out: T): T {
    const n = this.controlPoints, w = this.weights;
    if (control.length !== 3 * n) throw new Error(`a girth curve has ${n} control points, got ${control.length / 3}`);
    if (out.length < 3 * this.samples) throw new Error(`room for ${this.samples} points needed, got ${out.length / 3}`);
    for (let s = 0; s < this.samples; s++) {
      let x = 0, y = 0, z = 0;
      for (let k = 0; k < n; k++) {
        const c = w[s * n + k];
        if (c === 0) continue;
        x += c * control[3 * k];
        y += c * control[3 * k + 1];
        z += c * control[3 * k + 2];
      }
      out[3 * s] = x;
      out[3 * s + 1] = y;
      out[3 * s + 2] = z;
    }
    return out;
  }

  /** Length (m) of the closed polyline through the samples: the curve's length, with enough of them. */
  length(control: ArrayLike<number>): number {
    const p = this.points(control, new Float32Array(3 * this.samples));
    const m = this.samples;
    let len = 0;
    for (let i = 0; i < m; i++) {
      const j = (i + 1) % m;
      len += Math.hypot(p[3 * j] - p[3 * i], p[3 * j + 1] - p[3 * i + 1], p[3 * j + 2] - p[3 * i + 2]);
    }
    return len;
  }
}
