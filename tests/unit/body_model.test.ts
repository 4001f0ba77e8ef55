// The body made from measurements (web/src/body_model): every given girth within 1 cm and the
// height within 0.5 cm over women's and men's size charts; clear messages for what the model
// cannot make; a valid rigged GLB.
import { validateBytes } from 'gltf-validator';
import { describe, expect, it } from 'vitest';
import { readGltf } from '../../web/src/io/gltf';
import { MeasurementError } from '../../web/src/body_model/make_body';
import { loadBodyModel, makeBodySync } from '../../web/src/body_model/node';
import { evaluateBody, defaultParams } from '../../web/src/body_model/model';
import { measureBody, MEASUREMENT_KEYS, hullPerimeter } from '../../web/src/body_model/measure';
import { parseMeasurements } from '../../web/src/body_model/solve';
import { MEASUREMENT_SETS } from './body_measurement_sets';

describe('body model', () => {
  it('reads the asset: hm08 body, 36 joints, skin weights summing to 1', () => {
    const { model } = loadBodyModel();
    expect(model.vertexCount).toBe(13380);
    expect(model.triangles.length / 3).toBe(26756);
    expect(model.jointNames).toHaveLength(36);
    for (let v = 0; v < model.vertexCount; v += 97) {
      const s = model.skinWeights[4 * v] + model.skinWeights[4 * v + 1] + model.skinWeights[4 * v + 2] + model.skinWeights[4 * v + 3];
      expect(s).toBeCloseTo(1, 5);
    }
  });

  it('measures the default body plausibly, and a convex hull perimeter exactly', () => {
    const { model, setup } = loadBodyModel();
    const m = measureBody(model, setup, evaluateBody(model, defaultParams()), new Set(MEASUREMENT_KEYS));
    expect(m.height).toBeGreaterThan(150);
    expect(m.height).toBeLessThan(180);
    expect(m.waist!).toBeLessThan(m.hips!);
    expect(m.inseam!).toBeLessThan(m.height! / 2 + 5);
    // a unit square with an inner point: perimeter 4
    expect(hullPerimeter(Float64Array.from([0, 0, 1, 0, 1, 1, 0, 1, 0.5, 0.5]), 5)).toBeCloseTo(4, 12);
  });

  it(`reaches every given measurement over ${MEASUREMENT_SETS.length} size-chart sets (girths 1 cm, height 0.5 cm)`, () => {
    const worst: Record<string, number> = {};
    for (const set of MEASUREMENT_SETS) {
      const made = makeBodySync(set.m);
      for (const row of made.report.measurements) {
        if (row.target === undefined) continue;
        worst[row.key] = Math.max(worst[row.key] ?? 0, Math.abs(row.error!));
        expect(Math.abs(row.error!), `${set.name}: ${row.key} ${row.made} for ${row.target}`).toBeLessThanOrEqual(row.key === 'height' ? 0.5 : row.key === 'weight' ? 2 : 1);
      }
    }
    console.log('worst |error| per measurement (cm, kg):', JSON.stringify(worst));
  });

  it('takes inches and pounds, and chest for bust', () => {
    const t = parseMeasurements({ height_in: 70, chest_in: 40, weight_lb: 176, gender: 1 });
    expect(t.values.height).toBeCloseTo(177.8, 6);
    expect(t.values.bust).toBeCloseTo(101.6, 6);
    expect(t.values.weight).toBeCloseTo(79.83, 2);
  });

  it('names the measurement it cannot make', () => {
    expect(() => makeBodySync({ height_cm: 250 })).toThrow(/height_cm 250 .*outside the model's range/);
    expect(() => makeBodySync({ gender: 0, height_cm: 165, waist_cm: 130, hips_cm: 85 })).toThrow(MeasurementError);
    try {
      makeBodySync({ gender: 0, height_cm: 165, waist_cm: 130, hips_cm: 85 });
    } catch (e) {
      expect((e as Error).message).toMatch(/^(waist|hips) /);
    }
    expect(() => makeBodySync({ waist_cm: 70, shoe_size: 40 })).toThrow(/unknown measurement 'shoe_size'/);
    expect(() => makeBodySync({ gender: 2 })).toThrow(/gender 2/);
    // approximate: the closest body, with the miss reported
    const near = makeBodySync({ gender: 0, height_cm: 165, waist_cm: 130, hips_cm: 85 }, { approximate: true });
    expect(near.report.out_of_range.length).toBeGreaterThan(0);
  });

  it('writes a valid rigged GLB in the rest pose (glTF-Validator: 0 errors), read back as a skinned body', async () => {
    const made = makeBodySync({ gender: 0, height_cm: 168, bust_cm: 92, waist_cm: 74, hips_cm: 100 });
    const report = await validateBytes(made.glb, { maxIssues: 20 });
    expect(report.issues.messages.filter((m: { severity: number }) => m.severity === 0)).toEqual([]);
    const back = readGltf(made.glb, 'me.glb');
    expect(back.mesh.positions.length).toBe(3 * 13380);
    expect(back.skeleton?.names).toHaveLength(36);
    let minY = Infinity, maxY = -Infinity;
    for (let i = 1; i < back.mesh.positions.length; i += 3) { minY = Math.min(minY, back.mesh.positions[i]); maxY = Math.max(maxY, back.mesh.positions[i]); }
    expect(minY).toBeCloseTo(0, 4);
    expect(maxY * 100).toBeCloseTo(168, 0);
  });
});
