// Closed uniform cubic B-spline of the girth curves (§5.4), the same curve as the core's
// GirthCurve: control point k sits over parameter u = k / n. Evaluated here so that a
// dragged handle updates the curve and its length without a round trip to the worker.

/** Writes `samples` points of the closed curve (3 each) into `out`. */
export function sampleClosedBSpline(control: ArrayLike<number>, samples: number, out = new Float32Array(3 * samples)): Float32Array {
  const n = control.length / 3;
  for (let s = 0; s < samples; s++) {
    const u = (s / samples) * n;
    const seg = Math.floor(u), t = u - seg;
    // Uniform cubic basis over control points seg-1 .. seg+2 (periodic); at t = 0 the curve is
    // at (P[seg-1] + 4 P[seg] + P[seg+1]) / 6, i.e. over control point seg.
    const t2 = t * t, t3 = t2 * t;
    const b0 = (1 - 3 * t + 3 * t2 - t3) / 6, b1 = (4 - 6 * t2 + 3 * t3) / 6, b2 = (1 + 3 * t + 3 * t2 - 3 * t3) / 6, b3 = t3 / 6;
    const i0 = 3 * ((seg - 1 + n) % n), i1 = 3 * (seg % n), i2 = 3 * ((seg + 1) % n), i3 = 3 * ((seg + 2) % n);
    for (let c = 0; c < 3; c++) {
      out[3 * s + c] = b0 * control[i0 + c] + b1 * control[i1 + c] + b2 * control[i2 + c] + b3 * control[i3 + c];
    }
  }
  return out;
}

/** Arc length (m) of the closed curve, by a fine polyline (error well under 0.1 mm for a girth). */
export function closedBSplineLength(control: ArrayLike<number>, samplesPerSegment = 24): number {
  const n = control.length / 3;
  const m = Math.max(n * samplesPerSegment, 8);
  const p = sampleClosedBSpline(control, m);
  let len = 0;
  for (let i = 0; i < m; i++) {
    const j = (i + 1) % m;
    len += Math.hypot(p[3 * j] - p[3 * i], p[3 * j + 1] - p[3 * i + 1], p[3 * j + 2] - p[3 * i + 2]);
  }
  return len;
}

/** Unit normal of a plane tilted by (about X, about Z) degrees from horizontal (+Y). */
export function tiltedNormal(tiltX_deg: number, tiltZ_deg: number): [number, number, number] {
  const a = (tiltX_deg * Math.PI) / 180, b = (tiltZ_deg * Math.PI) / 180;
  // R_z(b) R_x(a) (0, 1, 0)
  const y0 = Math.cos(a), z0 = Math.sin(a);
  return [-Math.sin(b) * y0, Math.cos(b) * y0, z0];
}
