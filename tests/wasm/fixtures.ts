// Procedural bodies, skeletons and garments with known answers, for the WASM tests and the
// benchmark. Everything in metres; tubes run along +X (arms) or +Y (torso).
import type { MeshData, SkeletonData } from '../../web/src/io/types';

export type Vec3 = [number, number, number];

/** A polyline axis with a radius per point: the path of a tube. */
export interface TubePath {
  points: Vec3[];
  radius: (i: number, angle: number) => number;
}

/** A tube around a path: rings of `segments` vertices; closed with caps if `capped`. */
export function tube(path: TubePath, segments: number, capped: boolean): MeshData {
  const { points } = path;
  const n = points.length;
  const pos: number[] = [];
  const idx: number[] = [];
  let prevNormal: Vec3 | undefined;
  for (let i = 0; i < n; i++) {
    const a = points[Math.max(i - 1, 0)], b = points[Math.min(i + 1, n - 1)];
    const t = normalize(sub(b, a));
    // A frame that turns with the path (parallel transport of the previous normal).
    let nrm: Vec3 = prevNormal ?? (Math.abs(t[1]) < 0.9 ? [0, 1, 0] : [1, 0, 0]);
    nrm = normalize(sub(nrm, scale(t, dot(nrm, t))));
    prevNormal = nrm;
    const bin = cross(t, nrm);
    for (let k = 0; k < segments; k++) {
      const ang = (2 * Math.PI * k) / segments;
      const r = path.radius(i, ang);
      const d = add(scale(nrm, Math.cos(ang) * r), scale(bin, Math.sin(ang) * r));
      pos.push(...add(points[i], d));
    }
  }
  for (let i = 0; i + 1 < n; i++)
    for (let k = 0; k < segments; k++) {
      const a = i * segments + k, b = i * segments + ((k + 1) % segments);
      const c = a + segments, d = b + segments;
      idx.push(a, c, b, b, c, d);
    }
  if (capped) {
    const first = pos.length / 3;
    pos.push(...points[0]);
    const last = first + 1;
    pos.push(...points[n - 1]);
    const top = (n - 1) * segments;
    for (let k = 0; k < segments; k++) {
      const k1 = (k + 1) % segments;
      idx.push(first, k, k1);
      idx.push(last, top + k1, top + k);
    }
  }
  return orientOutward({ positions: Float64Array.from(pos), indices: Uint32Array.from(idx) }, points);
}

// Makes triangles face away from the axis (the winding above depends on the frame's handedness).
function orientOutward(m: MeshData, axis: Vec3[]): MeshData {
  const p = m.positions, f = m.indices;
  let score = 0;
  for (let t = 0; t < f.length; t += 3) {
    const a = vec(p, f[t]), b = vec(p, f[t + 1]), c = vec(p, f[t + 2]);
    const centre = scale(add(add(a, b), c), 1 / 3);
    const nearest = axis.reduce((best, q) => (len(sub(q, centre)) < len(sub(best, centre)) ? q : best), axis[0]);
    score += dot(cross(sub(b, a), sub(c, a)), sub(centre, nearest));
  }
  if (score < 0) for (let t = 0; t < f.length; t += 3) [f[t + 1], f[t + 2]] = [f[t + 2], f[t + 1]];
  return m;
}

/** Points from a to b, `count` of them, ends included. */
export function line(a: Vec3, b: Vec3, count: number): Vec3[] {
  return Array.from({ length: count }, (_, i) => add(a, scale(sub(b, a), i / (count - 1))));
}

/** An arm along +X: shoulder at the origin, elbow at 0.3 m, wrist at 0.6 m, bent at the elbow
 * by `elbowDeg` about +Z (the forearm turns towards +Y). */
export function armPath(elbowDeg: number, count: number, x0 = 0, x1 = 0.6): Vec3[] {
  const rad = (elbowDeg * Math.PI) / 180;
  return line([x0, 0, 0], [x1, 0, 0], count).map(([x]) => {
    if (x <= 0.3) return [x, 0, 0];
    const s = x - 0.3;
    return [0.3 + s * Math.cos(rad), s * Math.sin(rad), 0];
  });
}

export function armSkeleton(elbowDeg: number): SkeletonData {
  const [s, e, w, h] = [0, 0.3, 0.6, 0.68].map((x) => armPoint(elbowDeg, x));
  return {
    names: ['upperarm.L', 'lowerarm.L', 'wrist.L'],
    parents: Int32Array.from([-1, 0, 1]),
    heads: Float64Array.from([...s, ...e, ...w]),
    tails: Float64Array.from([...e, ...w, ...h]),
  };
}

export function armPoint(elbowDeg: number, x: number): Vec3 {
  const rad = (elbowDeg * Math.PI) / 180;
  if (x <= 0.3) return [x, 0, 0];
  return [0.3 + (x - 0.3) * Math.cos(rad), (x - 0.3) * Math.sin(rad), 0];
}

/** A closed arm body of radius r bent at the elbow. */
export function armBody(elbowDeg: number, r = 0.04): MeshData {
  return tube({ points: armPath(elbowDeg, 61, -0.05, 0.7), radius: () => r }, 24, true);
}

/** An open sleeve of radius r around the straight arm, from x0 to x1. */
export function sleeve(r = 0.055, x0 = 0.05, x1 = 0.55, rings = 41, segments = 20): MeshData {
  return tube({ points: line([x0, 0, 0], [x1, 0, 0], rings), radius: () => r }, segments, false);
}

/** A vertical closed cylinder body (a torso) and its one-bone skeleton along +Y. */
export function cylinderBody(r = 0.15, y0 = 0, y1 = 1.0): MeshData {
  return tube({ points: line([0, y0, 0], [0, y1, 0], 41), radius: () => r }, 48, true);
}

export function spineSkeleton(y0 = 0.05, y1 = 0.95): SkeletonData {
  return {
    names: ['spine01', 'spine02'],
    parents: Int32Array.from([-1, 0]),
    heads: Float64Array.from([0, y0, 0, 0, (y0 + y1) / 2, 0]),
    tails: Float64Array.from([0, (y0 + y1) / 2, 0, 0, y1, 0]),
  };
}

/** An open vertical tube garment, radius r(y, angle), between y0 and y1. */
export function cylinderGarment(radius: (y: number, angle: number) => number, y0 = 0.2, y1 = 0.8, rings = 31, segments = 40): MeshData {
  const pts = line([0, y0, 0], [0, y1, 0], rings);
  return tube({ points: pts, radius: (i, a) => radius(pts[i][1], a) }, segments, false);
}

export function vertex(m: MeshData | Float64Array, i: number): Vec3 {
  const p = m instanceof Float64Array ? m : m.positions;
  return [p[3 * i], p[3 * i + 1], p[3 * i + 2]];
}

export function edges(indices: Uint32Array): [number, number][] {
  const seen = new Set<string>();
  const out: [number, number][] = [];
  for (let t = 0; t < indices.length; t += 3)
    for (let k = 0; k < 3; k++) {
      const a = indices[t + k], b = indices[t + ((k + 1) % 3)];
      const key = a < b ? `${a},${b}` : `${b},${a}`;
      if (!seen.has(key)) seen.add(key), out.push([Math.min(a, b), Math.max(a, b)]);
    }
  return out;
}

const vec = (p: Float64Array, i: number): Vec3 => [p[3 * i], p[3 * i + 1], p[3 * i + 2]];
export const add = (a: Vec3, b: Vec3): Vec3 => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
export const sub = (a: Vec3, b: Vec3): Vec3 => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
export const scale = (a: Vec3, s: number): Vec3 => [a[0] * s, a[1] * s, a[2] * s];
export const dot = (a: Vec3, b: Vec3): number => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
export const cross = (a: Vec3, b: Vec3): Vec3 => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export const len = (a: Vec3): number => Math.hypot(a[0], a[1], a[2]);
export const normalize = (a: Vec3): Vec3 => scale(a, 1 / (len(a) || 1));
