// The core's exports for the app's display: the distance field the heat map is coloured by
// (gf_distance_field_*), on a closed UV sphere of radius 0.2 m against the exact distance to its
// triangles (and the worker's reuse of it for vertices that barely moved), and the girth curve weights the page draws and measures girths with
// (gf_girth_curve_weights), against the uniform cubic B-spline written out here.
import { beforeAll, describe, expect, it } from 'vitest';
import { CoreError, GIRTH_CONTROL_POINTS, type GarmentFitCore } from '../../web/src/core/core';
import { GirthCurveSampler } from '../../web/src/core/girth_sampler';
import { loadCoreNode } from '../../web/src/core/node';
import { HeatDistances } from '../../web/src/worker/heat_distances';

let core: GarmentFitCore;
beforeAll(async () => {
  core = await loadCoreNode();
});


/** A UV sphere (rings x segments), outward triangles. */
function sphere(radius: number, rings: number, segments: number): { positions: Float64Array; indices: Uint32Array } {
  const p: number[] = [0, radius, 0];
  for (let r = 1; r < rings; r++) {
    const phi = (Math.PI * r) / rings;
    for (let s = 0; s < segments; s++) {
      const th = (2 * Math.PI * s) / segments;
      p.push(radius * Math.sin(phi) * Math.cos(th), radius * Math.cos(phi), radius * Math.sin(phi) * Math.sin(th));
    }
  }
  p.push(0, -radius, 0);
  const bottom = p.length / 3 - 1, ring = (r: number, s: number) => 1 + (r - 1) * segments + (s % segments);
  const ix: number[] = [];
  for (let s = 0; s < segments; s++) ix.push(0, ring(1, s + 1), ring(1, s));
  for (let r = 1; r + 1 < rings; r++) {
    for (let s = 0; s < segments; s++) {
      ix.push(ring(r, s), ring(r, s + 1), ring(r + 1, s + 1));
      ix.push(ring(r, s), ring(r + 1, s + 1), ring(r + 1, s));
    }
  }
  for (let s = 0; s < segments; s++) ix.push(bottom, ring(rings - 1, s), ring(rings - 1, s + 1));
  return { positions: Float64Array.from(p), indices: Uint32Array.from(ix) };
}

// Exact distance from q to the mesh: per triangle, the projection onto its plane when it falls
// inside the face, else the closest of its edges.
function bruteForce(mesh: { positions: Float64Array; indices: Uint32Array }, q: number[]): number {
  const P = mesh.positions;
  const v = (i: number) => [P[3 * i], P[3 * i + 1], P[3 * i + 2]];
  const sub = (a: number[], b: number[]) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const dot = (a: number[], b: number[]) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const segment = (a: number[], b: number[]) => {
    const ab = sub(b, a), t = Math.min(Math.max(dot(sub(q, a), ab) / dot(ab, ab), 0), 1);
    const d = sub(q, [a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]]);
    return dot(d, d);
  };
  let best = Infinity;
  for (let t = 0; t < mesh.indices.length; t += 3) {
    const a = v(mesh.indices[t]), b = v(mesh.indices[t + 1]), c = v(mesh.indices[t + 2]);
    const ab = sub(b, a), ac = sub(c, a), ap = sub(q, a);
    const d00 = dot(ab, ab), d01 = dot(ab, ac), d11 = dot(ac, ac), d20 = dot(ap, ab), d21 = dot(ap, ac);
    const den = d00 * d11 - d01 * d01;
    const bv = (d11 * d20 - d01 * d21) / den, bw = (d00 * d21 - d01 * d20) / den;
    if (bv >= 0 && bw >= 0 && bv + bw <= 1) {
      const d = sub(q, [a[0] + bv * ab[0] + bw * ac[0], a[1] + bv * ab[1] + bw * ac[1], a[2] + bv * ab[2] + bw * ac[2]]);
      best = Math.min(best, dot(d, d));
    } else {
      best = Math.min(best, segment(a, b), segment(b, c), segment(c, a));
    }
  }
  return Math.sqrt(best);
}

describe('distance field', () => {
  const body = sphere(0.2, 24, 32);

  it('gives the exact distance within the cap, negative inside, and the cap beyond it', () => {
    const field = core.createDistanceField(body);
    const points: number[] = [];
    // Points on rays through the centre, from 4 cm inside to 8 cm outside the sphere.
    for (let k = 0; k < 200; k++) {
      const u = 2 * ((k * 0.618034) % 1) - 1, th = k * 2.399963;
      const dir = [Math.sqrt(1 - u * u) * Math.cos(th), u, Math.sqrt(1 - u * u) * Math.sin(th)];
      const r = 0.16 + 0.12 * ((k * 0.754877) % 1);
      points.push(r * dir[0], r * dir[1], r * dir[2]);
    }
    const d = field.signedDistances(Float64Array.from(points), 0.05);
    expect(d).toHaveLength(200);
    let far = 0, inside = 0;
    for (let i = 0; i < d.length; i++) {
      const q = points.slice(3 * i, 3 * i + 3);
      const exact = bruteForce(body, q);
      const r = Math.hypot(q[0], q[1], q[2]);
      if (exact >= 0.05) {
        far++;
        expect(d[i]).toBeCloseTo(0.05, 6);
      } else expect(Math.abs(d[i])).toBeCloseTo(exact, 6);
      if (r < 0.195) {
        inside++;
        expect(d[i]).toBeLessThan(0);
      } else if (r > 0.205) expect(d[i]).toBeGreaterThan(0);
    }
    // The rays cover all three cases.
    expect(far).toBeGreaterThan(10);
    expect(inside).toBeGreaterThan(10);
    field.dispose();
  });

  it('keeps the distance of a point that moved less than reuse_m in the heat map, and measures one that moved more', () => {
    const heat = new HeatDistances(core.createDistanceField(body), 0.05, 1e-4);
    const p = Float64Array.from([0, 0, 0.23, 0, 0.22, 0]);
    const first = heat.of(p);
    expect(first[0]).toBeCloseTo(0.03, 2);
    p[2] += 5e-5; // first point: 0.05 mm
    p[4] += 0.01; // second: 1 cm further out
    const second = heat.of(p);
    expect(second[0]).toBe(first[0]);
    expect(second[1]).toBeCloseTo(first[1] + 0.01, 4);
    // Without reuse the moved point is measured again (0.05 mm further).
    const fresh = new HeatDistances(core.createDistanceField(body), 0.05, 0);
    expect(fresh.of(p)[0]).toBeCloseTo(first[0] + 5e-5, 6);
    // Another vertex count starts over.
    expect(heat.of(Float64Array.from([0, 0, 0.3]))[0]).toBeCloseTo(0.05, 6);
    heat.dispose();
    fresh.dispose();
  });

  it('refuses a bad cap, a bad mesh and a disposed field with a CoreError', () => {
    const field = core.createDistanceField(body);
    expect(() => field.signedDistances(Float64Array.from([0, 0, 0]), 0)).toThrow(/cap must be positive/);
    expect(() => field.signedDistances(Float64Array.from([0, 0]), 0.05)).toThrow(CoreError);
    field.dispose();
    expect(() => field.signedDistances(Float64Array.from([0, 0, 0]), 0.05)).toThrow(/disposed/);
    const bad = { positions: body.positions, indices: Uint32Array.from([0, 1, 100000]) };
    expect(() => core.createDistanceField(bad)).toThrow(/refers to vertex 100000/);
    // The module keeps working.
    const again = core.createDistanceField(body);
    expect(again.signedDistances(Float64Array.from([0, 0, 0.22]), 0.05)[0]).toBeCloseTo(0.02, 2);
    again.dispose();
  });
});

describe('girth curve weights', () => {
  const n = GIRTH_CONTROL_POINTS;

  // The closed uniform cubic B-spline, control point k over parameter k / n (wasm-core/src/girth.h).
  function reference(control: number[], samples: number): number[] {
    const out: number[] = [];
    for (let s = 0; s < samples; s++) {
      const u = (s / samples) * n, seg = Math.floor(u), t = u - seg;
      const b = [(1 - t) ** 3 / 6, (3 * t ** 3 - 6 * t ** 2 + 4) / 6, (-3 * t ** 3 + 3 * t ** 2 + 3 * t + 1) / 6, t ** 3 / 6];
      for (let c = 0; c < 3; c++) {
        let v = 0;
        for (let i = 0; i < 4; i++) v += b[i] * control[3 * ((seg - 1 + i + n) % n) + c];
        out.push(v);
      }
    }
    return out;
  }

  it('evaluate the B-spline: four weights per point summing to 1, the curve over each control point', () => {
    const samples = 96;
    const sampler = new GirthCurveSampler(n, samples, core.girthCurveWeights(n, samples));
    for (let s = 0; s < samples; s++) {
      const row = sampler.weights.subarray(s * n, (s + 1) * n);
      expect(row.reduce((a, b) => a + b, 0)).toBeCloseTo(1, 12);
      expect(row.filter((w) => w !== 0).length).toBeLessThanOrEqual(4);
    }
    const control: number[] = [];
    for (let k = 0; k < n; k++) control.push(0.15 * Math.cos((2 * Math.PI * k) / n) + 0.01 * (k % 3), 1.1 + 0.002 * k, 0.12 * Math.sin((2 * Math.PI * k) / n));
    const p = sampler.points(control, new Float32Array(3 * samples));
    const ref = reference(control, samples);
    for (let i = 0; i < ref.length; i++) expect(p[i]).toBeCloseTo(ref[i], 6);
    // At u = k / n: (P[k-1] + 4 P[k] + P[k+1]) / 6.
    const k = 5, at = (k * samples) / n;
    expect(p[3 * at]).toBeCloseTo((control[3 * (k - 1)] + 4 * control[3 * k] + control[3 * (k + 1)]) / 6, 6);
  });

  it('measure a circle: the curve of a regular polygon of radius R is a near-circle of radius R (4 + 2 cos(2 pi / n)) / 6', () => {
    const sampler = new GirthCurveSampler(n, 24 * n, core.girthCurveWeights(n, 24 * n));
    const control: number[] = [];
    for (let k = 0; k < n; k++) control.push(0.2 * Math.cos((2 * Math.PI * k) / n), 1, 0.2 * Math.sin((2 * Math.PI * k) / n));
    const r = (0.2 * (4 + 2 * Math.cos((2 * Math.PI) / n))) / 6;
    expect(Math.abs(sampler.length(control) - 2 * Math.PI * r)).toBeLessThan(2e-4);
  });

  it('refuse fewer than 4 control points', () => {
    expect(() => core.girthCurveWeights(3, 10)).toThrow(/at least 4 control points/);
  });
});
