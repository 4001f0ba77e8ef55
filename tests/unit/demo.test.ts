// The demo dress (web/src/demo/dress.ts) on a procedural body: a torso made of a stack of
// ellipses, two leg cylinders, two arm cylinders hanging beside the torso, and a head.
import { describe, expect, it } from 'vitest';
import { makeDemoDress } from '../../web/src/demo/dress';
import { InputError } from '../../web/src/io/types';

// Torso ellipses (y, semi-axis along x, semi-axis along z), bottom to top.
const TORSO: [number, number, number][] = [
  [0.8, 0.15, 0.1],
  [0.85, 0.17, 0.115],
  [0.95, 0.16, 0.11],
  [1.05, 0.13, 0.1],
  [1.15, 0.14, 0.105],
  [1.25, 0.15, 0.11],
  [1.35, 0.15, 0.1],
  [1.45, 0.09, 0.07],
];
const LEG = { x: 0.085, radius: 0.07, y0: 0, y1: 0.9 };
const ARM = { x: 0.28, radius: 0.04, y0: 0.8, y1: 1.42 };
const HEAD = { y0: 1.5, y1: 1.75, radius: 0.09 };

/** Semi-axes of the torso at height y (linear between the listed ellipses), or null outside. */
function torsoAt(y: number): [number, number] | null {
  for (let i = 0; i + 1 < TORSO.length; i++) {
    const [ya, aa, ba] = TORSO[i];
    const [yb, ab, bb] = TORSO[i + 1];
    if (y >= ya && y <= yb) {
      const t = (y - ya) / (yb - ya);
      return [aa + t * (ab - aa), ba + t * (bb - ba)];
    }
  }
  return null;
}

/** A closed tube through elliptical rings (x0, z0 centre), capped at both ends. */
function addTube(
  pos: number[],
  idx: number[],
  x0: number,
  z0: number,
  rings: [number, number, number][],
  segs = 48,
): void {
  const base = pos.length / 3;
  for (const [y, a, b] of rings) {
    for (let j = 0; j < segs; j++) {
      const t = (2 * Math.PI * j) / segs;
      pos.push(x0 + a * Math.sin(t), y, z0 + b * Math.cos(t));
    }
  }
  for (let k = 0; k + 1 < rings.length; k++) {
    for (let j = 0; j < segs; j++) {
      const a = base + k * segs + j;
      const b = base + k * segs + ((j + 1) % segs);
      idx.push(a, b + segs, a + segs, a, b, b + segs);
    }
  }
  const bottom = pos.length / 3;
  pos.push(x0, rings[0][0], z0);
  const top = bottom + 1;
  pos.push(x0, rings[rings.length - 1][0], z0);
  const last = base + (rings.length - 1) * segs;
  for (let j = 0; j < segs; j++) {
    idx.push(bottom, base + ((j + 1) % segs), base + j);
    idx.push(top, last + j, last + ((j + 1) % segs));
  }
}

function cylinder(y0: number, y1: number, r: number, n = 10): [number, number, number][] {
  return Array.from({ length: n + 1 }, (_, i) => [y0 + ((y1 - y0) * i) / n, r, r]);
}

function proceduralBody() {
  const pos: number[] = [];
  const idx: number[] = [];
  addTube(pos, idx, 0, 0, TORSO);
  for (const s of [-1, 1]) {
    addTube(pos, idx, s * LEG.x, 0, cylinder(LEG.y0, LEG.y1, LEG.radius));
    addTube(pos, idx, s * ARM.x, 0, cylinder(ARM.y0, ARM.y1, ARM.radius));
  }
  addTube(pos, idx, 0, 0, cylinder(HEAD.y0, HEAD.y1, HEAD.radius, 4));
  return { positions: Float64Array.from(pos), indices: Uint32Array.from(idx) };
}

const body = proceduralBody();
const dress = makeDemoDress(body);
const { positions: P, indices: T, info } = dress;
const nv = P.length / 3;
const v = (i: number): [number, number, number] => [P[3 * i], P[3 * i + 1], P[3 * i + 2]];

/** Centre (mean of x and z) of dress ring k. */
function ringCentre(k: number): [number, number] {
  let sx = 0;
  let sz = 0;
  for (let j = 0; j < info.segments; j++) {
    sx += P[3 * (k * info.segments + j)];
    sz += P[3 * (k * info.segments + j) + 2];
  }
  return [sx / info.segments, sz / info.segments];
}

/** Fourier sine coefficient of ring k's radius at `waves` waves. */
function sineCoefficient(k: number, waves: number, centre = ringCentre(k)): number {
  let s = 0;
  for (let j = 0; j < info.segments; j++) {
    const [x, , z] = v(k * info.segments + j);
    const r = Math.hypot(x - centre[0], z - centre[1]);
    s += r * Math.sin((waves * 2 * Math.PI * j) / info.segments);
  }
  return (2 * s) / info.segments;
}

describe('makeDemoDress', () => {
  it('has the expected vertex and triangle counts', () => {
    expect(info.rings).toBe(36);
    expect(info.segments).toBe(96);
    expect(nv).toBe(36 * 96);
    expect(T.length / 3).toBe(35 * 96 * 2);
    const small = makeDemoDress(body, { rings: 10, segments: 40 });
    expect(small.positions.length / 3).toBe(400);
    expect(small.indices.length / 3).toBe(9 * 40 * 2);
  });

  it('spans from under the arms to above the knee', () => {
    // No arm joins this torso, so the top falls back to 74% of the stature less 2 cm.
    expect(info.topY).toBeCloseTo(0.74 * 1.75 - 0.02, 6);
    expect(info.hemY).toBeCloseTo(0.36 * 1.75, 6);
    expect(info.hipY).toBeGreaterThan(0.8);
    expect(info.hipY).toBeLessThan(0.9);
    let minY = Infinity;
    let maxY = -Infinity;
    for (let i = 0; i < nv; i++) {
      minY = Math.min(minY, P[3 * i + 1]);
      maxY = Math.max(maxY, P[3 * i + 1]);
    }
    expect(maxY).toBeCloseTo(info.topY, 9);
    expect(minY).toBeCloseTo(info.hemY, 9);
  });

  it('has finite coordinates and no degenerate triangle', () => {
    expect(P.every((x) => Number.isFinite(x))).toBe(true);
    let minArea = Infinity;
    for (let t = 0; t < T.length; t += 3) {
      const [a, b, c] = [v(T[t]), v(T[t + 1]), v(T[t + 2])];
      const u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
      const w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
      const n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
      minArea = Math.min(minArea, 0.5 * Math.hypot(n[0], n[1], n[2]));
    }
    expect(minArea).toBeGreaterThan(1e-5);
  });

  it('is a consistently oriented manifold with two open boundary loops', () => {
    const directed = new Set<string>();
    const undirected = new Map<string, number>();
    let repeated = 0;
    for (let t = 0; t < T.length; t += 3) {
      for (let e = 0; e < 3; e++) {
        const a = T[t + e];
        const b = T[t + ((e + 1) % 3)];
        const key = `${a},${b}`;
        if (directed.has(key)) repeated++; // each directed edge once: consistent winding
        directed.add(key);
        const u = a < b ? `${a},${b}` : `${b},${a}`;
        undirected.set(u, (undirected.get(u) ?? 0) + 1);
      }
    }
    expect(repeated).toBe(0);
    let boundary = 0;
    let nonManifold = 0;
    let misplaced = 0;
    for (const [key, count] of undirected) {
      if (count > 2) nonManifold++;
      if (count === 1) {
        boundary++;
        const [a, b] = key.split(',').map(Number);
        const ya = P[3 * a + 1];
        // boundary edges run along the top edge or the hem
        if (P[3 * b + 1] !== ya || (ya !== info.topY && ya !== info.hemY)) misplaced++;
      }
    }
    expect(nonManifold).toBe(0);
    expect(misplaced).toBe(0);
    expect(boundary).toBe(2 * info.segments);
    expect(new Set(T).size).toBe(nv); // every vertex used
  });

  it('faces outwards (counter-clockwise seen from outside)', () => {
    let inward = 0;
    for (let t = 0; t < T.length; t += 3) {
      const [a, b, c] = [v(T[t]), v(T[t + 1]), v(T[t + 2])];
      const u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
      const w = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
      // the normal's horizontal part against the direction away from the vertical axis
      const nx = u[1] * w[2] - u[2] * w[1];
      const nz = u[0] * w[1] - u[1] * w[0];
      const cx = (a[0] + b[0] + c[0]) / 3;
      const cz = (a[2] + b[2] + c[2]) / 3;
      if (!(nx * cx + nz * cz > 0)) inward++;
    }
    expect(inward).toBe(0);
  });

  it('has a ruffled hem: its radius varies as a sine of the angle', () => {
    const hem = info.rings - 1;
    const centre = ringCentre(hem);
    // The body is symmetric in x, so the plain skirt's radius is even in the angle and the
    // sine coefficient at 14 waves is the flounce alone: its default peak swing, 18 mm.
    expect(sineCoefficient(hem, 14, centre)).toBeCloseTo(0.018, 3);
    expect(Math.abs(sineCoefficient(hem, 13, centre))).toBeLessThan(0.001);
    // Radius minus its fitted sine wave: what is left is the plain skirt, smooth in angle.
    let maxJump = 0;
    const plain: number[] = [];
    for (let j = 0; j < info.segments; j++) {
      const [x, , z] = v(hem * info.segments + j);
      const r = Math.hypot(x - centre[0], z - centre[1]);
      plain.push(r - 0.018 * Math.sin((14 * 2 * Math.PI * j) / info.segments));
    }
    for (let j = 0; j < info.segments; j++) maxJump = Math.max(maxJump, Math.abs(plain[j] - plain[(j + 1) % info.segments]));
    expect(maxJump).toBeLessThan(0.01);
    // Well above the flounce band there is no wave.
    expect(Math.abs(sineCoefficient(5, 14))).toBeLessThan(1e-4);
    // And the waves can be chosen.
    const d = makeDemoDress(body, { ruffleWaves: 9, ruffleAmplitude: 0.03, rings: 20 });
    let s = 0;
    const [cx, cz] = [0, 0];
    for (let j = 0; j < 96; j++) {
      const o = 3 * (19 * 96 + j);
      s += Math.hypot(d.positions[o] - cx, d.positions[o + 2] - cz) * Math.sin((9 * 2 * Math.PI * j) / 96);
    }
    expect((2 * s) / 96).toBeCloseTo(0.03, 3);
  });

  it('stays outside the torso, the legs and the arms', () => {
    let checkedTorso = 0;
    let minLegGap = Infinity;
    let minTorsoClearance = Infinity; // of the ellipses grown by 1 cm: > 1 means outside
    let minArmGap = Infinity;
    let maxXBesideArms = 0;
    for (let i = 0; i < nv; i++) {
      const [x, y, z] = v(i);
      const axes = torsoAt(y);
      if (axes) {
        checkedTorso++;
        const [a, b] = axes;
        minTorsoClearance = Math.min(minTorsoClearance, (x / (a + 0.01)) ** 2 + (z / (b + 0.01)) ** 2);
      }
      for (const s of [-1, 1]) {
        if (y <= LEG.y1) minLegGap = Math.min(minLegGap, Math.hypot(x - s * LEG.x, z) - LEG.radius);
        if (y >= ARM.y0 && y <= ARM.y1) {
          minArmGap = Math.min(minArmGap, Math.hypot(x - s * ARM.x, z) - ARM.radius);
          maxXBesideArms = Math.max(maxXBesideArms, Math.abs(x));
        }
      }
    }
    expect(checkedTorso).toBeGreaterThan(nv / 2);
    // outside the torso ellipses, at least about 1 cm clear of them
    expect(minTorsoClearance).toBeGreaterThan(1);
    // the arms are left out of the sections: the dress passes between them and the torso
    expect(minArmGap).toBeGreaterThan(0.01);
    expect(maxXBesideArms).toBeLessThan(ARM.x - ARM.radius);
    expect(minLegGap).toBeGreaterThan(0.01);
  });

  it('spans both legs with a skirt that widens below the hips', () => {
    const hem = info.rings - 1;
    let minHalfWidth = Infinity;
    for (let j = 0; j < info.segments; j++) {
      const [x] = v(hem * info.segments + j);
      if (Math.abs(Math.sin((2 * Math.PI * j) / info.segments)) > 0.99) minHalfWidth = Math.min(minHalfWidth, Math.abs(x));
    }
    expect(minHalfWidth).toBeGreaterThan(LEG.x + LEG.radius + 0.015);
    // the front centre of the hem is further out than that of the hip ring
    const hip = Math.round(((info.topY - info.hipY) / (info.topY - info.hemY)) * (info.rings - 1));
    expect(P[3 * (hem * info.segments) + 2]).toBeGreaterThan(P[3 * (hip * info.segments) + 2] + 0.03);
  });

  it('is deterministic', () => {
    const again = makeDemoDress(body);
    expect(again.positions.every((x, i) => x === P[i])).toBe(true);
    expect(again.indices.every((x, i) => x === T[i])).toBe(true);
  });

  it('rejects bad input with an InputError', () => {
    expect(() => makeDemoDress({ positions: new Float64Array(0), indices: new Uint32Array(0) })).toThrow(InputError);
    const nan = Float64Array.from(body.positions);
    nan[7] = NaN;
    expect(() => makeDemoDress({ positions: nan, indices: body.indices })).toThrow(InputError);
    const badIndex = Uint32Array.from(body.indices);
    badIndex[0] = 1e6;
    expect(() => makeDemoDress({ positions: body.positions, indices: badIndex })).toThrow(InputError);
    expect(() => makeDemoDress(body, { hemY: 1.3, topY: 1.0 })).toThrow(InputError);
    expect(() => makeDemoDress(body, { segments: 7.5 })).toThrow(InputError);
    // not a standing body in metres (this one is 17.5 cm tall)
    const flat = Float64Array.from(body.positions, (x, i) => (i % 3 === 1 ? x * 0.1 : x));
    expect(() => makeDemoDress({ positions: flat, indices: body.indices })).toThrow(InputError);
  });
});
