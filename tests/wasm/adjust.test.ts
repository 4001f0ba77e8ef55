// Local adjustment (paper §5-6) through the real WASM core, on cases with known answers.
import { beforeAll, describe, expect, it } from 'vitest';
import type { GarmentFitCore, FitSession } from '../../web/src/core/core';
import { loadCoreNode } from '../../web/src/core/node';
import type { MeshData } from '../../web/src/io/types';
import { cylinderBody, cylinderGarment, spineSkeleton, vertex } from './fixtures';

let core: GarmentFitCore;
beforeAll(async () => {
  core = await loadCoreNode();
});

const BODY_R = 0.15;
// The body is a 48-gon: its inscribed radius is what "outside" means.
const BODY_INNER_R = BODY_R * Math.cos(Math.PI / 48);

function fitOnCylinder(garment: MeshData, setup?: (s: FitSession) => void): { session: FitSession; fitted: Float64Array } {
  const session = core.createSession();
  session.setBody(cylinderBody(BODY_R));
  session.setBodySkeleton(spineSkeleton());
  session.setGarment(garment);
  setup?.(session);
  session.run('metrics');
  return { session, fitted: session.result() };
}

const radius = (p: Float64Array, i: number) => Math.hypot(p[3 * i], p[3 * i + 2]);

// Whether segment p[a] -> p[b] passes through triangle (p[i], p[j], p[k]) (Moller-Trumbore).
function segmentCrossesTriangle(p: Float64Array, a: number, b: number, i: number, j: number, k: number): boolean {
  const v = (x: number) => [p[3 * x], p[3 * x + 1], p[3 * x + 2]];
  const sub = (x: number[], y: number[]) => [x[0] - y[0], x[1] - y[1], x[2] - y[2]];
  const cross = (x: number[], y: number[]) => [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]];
  const dot = (x: number[], y: number[]) => x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
  const o = v(a), d = sub(v(b), o), t0 = v(i), e1 = sub(v(j), t0), e2 = sub(v(k), t0);
  const h = cross(d, e2), det = dot(e1, h);
  if (Math.abs(det) < 1e-30) return false;
  const s = sub(o, t0), u = dot(s, h) / det;
  if (u <= 0 || u >= 1) return false;
  const q = cross(s, e1), w = dot(d, q) / det;
  if (w <= 0 || u + w >= 1) return false;
  const t = dot(e2, q) / det;
  return t > 0 && t < 1;
}

describe('local adjustment', () => {
  it('pushes a tube that starts 2 cm inside a cylinder body out of it', () => {
    const garment = cylinderGarment(() => BODY_R - 0.02);
    const { session, fitted } = fitOnCylinder(garment);
    for (let i = 0; i < fitted.length / 3; i++) expect(radius(fitted, i)).toBeGreaterThan(BODY_INNER_R - 0.001);
    const m = session.report().metrics!;
    expect(m.garment_inside_body).toBe(0);
    expect(m.flipped_faces).toBe(0);
    session.dispose();
  });

  it('measures any garment positions on the scale of its report', () => {
    const garment = cylinderGarment(() => BODY_R - 0.02);
    const { session, fitted } = fitOnCylinder(garment);
    const report = session.report().metrics!;
    const again = session.measure(fitted);
    expect(again.garment_inside_body).toBe(report.garment_inside_body);
    expect(again.edge_strain_p95).toBeCloseTo(report.edge_strain_p95, 9);
    // The garment as given sits 2 cm inside the body: every vertex counts, nothing is strained.
    const designed = session.measure(Float64Array.from(garment.positions));
    expect(designed.garment_inside_body).toBe(1);
    expect(designed.edge_strain_p95).toBe(0);
    expect(() => session.measure(fitted.subarray(0, fitted.length - 3))).toThrow(/vertices/);
    session.dispose();
  });

  it('keeps the amplitude of a ruffled hem within 10%', () => {
    const amp = 0.012, waves = 10;
    // Snug at the waist (touching the body), flaring into a ruffle towards the hem at y = 0.2.
    const garment = cylinderGarment((y, a) => {
      const flare = Math.max(0, (0.45 - y) / 0.25);
      return BODY_R + 0.004 + 0.05 * flare + amp * flare * Math.sin(waves * a);
    }, 0.2, 0.8, 41, 80);
    const { session, fitted } = fitOnCylinder(garment);
    const amplitude = (p: Float64Array) => {
      const hem = [];
      for (let i = 0; i < 80; i++) hem.push(Math.hypot(p[3 * i], p[3 * i + 2]));
      return (Math.max(...hem) - Math.min(...hem)) / 2;
    };
    const before = amplitude(garment.positions), after = amplitude(fitted);
    expect(before).toBeCloseTo(amp, 3);
    expect(Math.abs(after / before - 1)).toBeLessThan(0.1);
    session.dispose();
  });

  it('meets a girth target of +4 cm ease within 0.5 cm', () => {
    const garment = cylinderGarment(() => BODY_R + 0.003);
    const plane = { point: [0, 0.5, 0] as [number, number, number], normal: [0, 1, 0] as [number, number, number] };
    const { session, fitted } = fitOnCylinder(garment, (s) => s.setGirths([{ plane, kind: 'ease', value_m: 0.04 }]));
    const g = session.report().girths![0];
    expect(g.target_cm).toBeCloseTo(g.body_cm + 4, 6);
    expect(Math.abs(g.after_cm - g.target_cm)).toBeLessThan(0.5);
    // Independently: the ring of vertices at y = 0.5 (ring 15 of 31) has the target perimeter.
    let perimeter = 0;
    const ring = 15 * 40;
    for (let k = 0; k < 40; k++) {
      const a = vertex(fitted, ring + k), b = vertex(fitted, ring + ((k + 1) % 40));
      perimeter += Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    }
    expect(Math.abs(perimeter * 100 - g.target_cm)).toBeLessThan(1.0);
    session.dispose();
  });

  it('holds a girth tighter than the body outside it, at the body', () => {
    // An ease of -3 cm asks for a loop shorter than the body under it: the garment stops at the
    // body (offset outside) instead of being pulled into it.
    const garment = cylinderGarment(() => BODY_R + 0.01);
    const plane = { point: [0, 0.5, 0] as [number, number, number], normal: [0, 1, 0] as [number, number, number] };
    const { session, fitted } = fitOnCylinder(garment, (s) => s.setGirths([{ plane, kind: 'ease', value_m: -0.03 }]));
    const report = session.report();
    const g = report.girths![0];
    expect(g.target_cm).toBeCloseTo(g.body_cm - 3, 6);
    expect(report.metrics!.garment_inside_body).toBe(0);
    expect(g.after_cm).toBeGreaterThan(g.body_cm);
    expect(g.after_cm).toBeLessThan(g.body_cm + 1.5);
    expect(report.counts.penetration_iterations).toBeLessThanOrEqual(2);
    for (let i = 0; i < fitted.length / 3; i++) expect(radius(fitted, i)).toBeGreaterThan(BODY_INNER_R - 0.001);
    session.dispose();
  });

  it('puts a second layer outside the first', () => {
    const inner = fitOnCylinder(cylinderGarment(() => BODY_R + 0.004));
    const layer: MeshData = { positions: inner.fitted, indices: cylinderGarment(() => 1).indices };
    inner.session.dispose();
    // The coat starts inside the sweater (at the body's surface) and must end outside it.
    const coat = cylinderGarment(() => BODY_R + 0.001, 0.25, 0.75, 26, 36);
    const { session, fitted } = fitOnCylinder(coat, (s) => s.addUnderLayer(layer));
    const innerR = Math.min(...Array.from({ length: layer.positions.length / 3 }, (_, i) => radius(layer.positions, i)));
    expect(innerR).toBeGreaterThan(BODY_INNER_R - 0.001);
    // Each coat vertex lies outside the sweater polygon (36 vs 40 segments: allow the chord sag).
    for (let i = 0; i < fitted.length / 3; i++) expect(radius(fitted, i)).toBeGreaterThan(innerR * Math.cos(Math.PI / 40) - 0.001);
    session.dispose();
  });

  it('keeps a lining under its shell when the body pushes the lining out', () => {
    // One garment of two nested tubes: a ruffled lining 5-15 mm inside the body and a shell
    // 5 mm outside it. Pushed out of the body, the ruffle keeps its depth and its crests would
    // go through the shell.
    const lining = cylinderGarment((_, a) => BODY_R - 0.005 - 0.005 * (1 + Math.sin(8 * a)), 0.3, 0.7, 21, 64);
    const shell = cylinderGarment(() => BODY_R + 0.005, 0.25, 0.75, 26, 36);
    const n = lining.positions.length / 3;
    const garment: MeshData = {
      positions: Float64Array.from([...lining.positions, ...shell.positions]),
      indices: Uint32Array.from([...lining.indices, ...Array.from(shell.indices, (i) => i + n)]),
    };
    const fit = (resolve: number) => {
      const { session, fitted } = fitOnCylinder(garment, (s) => s.setOption('resolve_self_crossings', resolve));
      const counts = session.report().counts;
      session.dispose();
      const liningMax = Math.max(...Array.from({ length: n }, (_, i) => radius(fitted, i)));
      // Edges of either tube through triangles of the other, counted here: each edge against
      // the triangles of the other tube in its own and the neighbouring cells of (angle, height).
      const f = garment.indices, split = lining.indices.length;
      const cell = (v: number) => [Math.floor(((Math.atan2(fitted[3 * v + 2], fitted[3 * v]) + Math.PI) / (2 * Math.PI)) * 24), Math.floor(fitted[3 * v + 1] / 0.05)];
      const grid = new Map<string, number[]>();
      for (let t = 0; t < f.length; t += 3)
        for (const key of new Set([0, 1, 2].map((k) => cell(f[t + k]).join(',')))) {
          if (!grid.has(key)) grid.set(key, []);
          grid.get(key)!.push(t);
        }
      let crossings = 0;
      for (let e = 0; e < f.length; e += 3)
        for (let k = 0; k < 3; k++) {
          const a = f[e + k], b = f[e + (k + 1) % 3];
          const [c, r] = cell(a), seen = new Set<number>();
          for (let dc = -1; dc <= 1; dc++)
            for (let dr = -1; dr <= 1; dr++)
              for (const t of grid.get(`${(c + dc + 24) % 24},${r + dr}`) ?? []) {
                if ((t < split) === (e < split) || seen.has(t)) continue;
                seen.add(t);
                crossings += segmentCrossesTriangle(fitted, a, b, f[t], f[t + 1], f[t + 2]) ? 1 : 0;
              }
        }
      return { counts, liningMax, crossings };
    };
    const off = fit(0);
    expect(off.crossings).toBeGreaterThan(100);   // the case is real: the crests go through
    const on = fit(1);
    expect(on.crossings).toBe(0);
    expect(on.counts.self_crossings).toBe(0);
    expect(on.liningMax).toBeGreaterThan(off.liningMax - 0.001);   // the ruffle is kept
  });
});
