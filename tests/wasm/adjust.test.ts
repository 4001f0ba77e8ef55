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
});
