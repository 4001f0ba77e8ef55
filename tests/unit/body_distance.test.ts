// The heat map's body distances (web/src/worker/body_distance.ts) on a closed UV sphere of
// radius 0.2 m: against the exact distance to the triangles (brute force), the sign inside and
// out, the cap, and the reuse of distances for points that barely moved.
import { describe, expect, it } from 'vitest';
import { BodyDistanceField } from '../../web/src/worker/body_distance';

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

describe('BodyDistanceField', () => {
  const body = sphere(0.2, 24, 32);

  it('gives the exact distance within the cap, negative inside, and the cap beyond it', () => {
    const field = new BodyDistanceField(body.positions, body.indices, 0.05);
    const points: number[] = [];
    // Points on rays through the centre, from 4 cm inside to 8 cm outside the sphere.
    for (let k = 0; k < 200; k++) {
      const u = 2 * ((k * 0.618034) % 1) - 1, th = k * 2.399963;
      const dir = [Math.sqrt(1 - u * u) * Math.cos(th), u, Math.sqrt(1 - u * u) * Math.sin(th)];
      const r = 0.16 + 0.12 * ((k * 0.754877) % 1);
      points.push(r * dir[0], r * dir[1], r * dir[2]);
    }
    const d = field.signedDistances(Float64Array.from(points));
    for (let i = 0; i < d.length; i++) {
      const q = points.slice(3 * i, 3 * i + 3);
      const exact = bruteForce(body, q);
      const inside = Math.hypot(q[0], q[1], q[2]) < 0.195;
      if (exact >= 0.05) expect(d[i]).toBeCloseTo(0.05, 6);
      else expect(Math.abs(d[i])).toBeCloseTo(exact, 6);
      if (inside) expect(d[i]).toBeLessThan(0);
      else if (Math.hypot(q[0], q[1], q[2]) > 0.205) expect(d[i]).toBeGreaterThan(0);
    }
  });

  it('keeps the distance of a point that moved less than reuse_m, and measures one that moved more', () => {
    const field = new BodyDistanceField(body.positions, body.indices, 0.05);
    const p = Float64Array.from([0, 0, 0.23, 0, 0.22, 0]);
    const first = field.signedDistances(p).slice();
    p[2] += 5e-5; // first point: 0.05 mm
    p[4] += 0.01; // second: 1 cm further out
    const second = field.signedDistances(p);
    expect(second[0]).toBe(first[0]);
    expect(second[1]).toBeCloseTo(first[1] + 0.01, 4);
    // Without reuse the moved point is measured again (0.05 mm further).
    expect(field.signedDistances(p, undefined, 0)[0]).toBeCloseTo(first[0] + 5e-5, 6);
  });
});
