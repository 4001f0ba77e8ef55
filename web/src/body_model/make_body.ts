// A shopper's body from their measurements, made on the device: solve the body model's
// parameters (solve.ts), skin it on the 36-joint rig, write a rigged GLB in the rest pose.
import { writeGlb } from '../io/glb_write';
import type { MeshData, SkeletonData } from '../io/types';
import { type BodyModel, type BodyParams, readBodyModel } from './model';
import { BODY_DENSITY_KG_M3, type GirthPlane, type MeasureSetup, type MeasurementKey, type Measurements, MEASUREMENT_KEYS, measureBody, measureSetup } from './measure';
import { type MeasurementInput, MeasurementError, parseMeasurements, solveBody, TOLERANCE } from './solve';

export { MeasurementError, parseMeasurements, readBodyModel, MEASUREMENT_KEYS, BODY_DENSITY_KG_M3, TOLERANCE };
export type { BodyModel, BodyParams, MeasurementInput, MeasurementKey, Measurements };

/** A loaded model with its measuring set-up (build once, make many bodies). */
export interface LoadedBodyModel { model: BodyModel; setup: MeasureSetup }

export function prepareBodyModel(bytes: Uint8Array): LoadedBodyModel {
  const model = readBodyModel(bytes);
  return { model, setup: measureSetup(model) };
}

/** One line of the report: the made body's measurement next to its target. */
export interface BodyMeasurementRow {
  key: MeasurementKey;
  unit: 'cm' | 'kg';
  made: number;
  target?: number;
  error?: number;
  tolerance?: number;
  within?: boolean;
}

export interface BodyReport {
  units: { length: 'cm'; weight: 'kg' };
  density_kg_m3: number;
  measurements: BodyMeasurementRow[];
  params: BodyParams;
  iterations: number;
  timings_ms: { solve: number; glb: number; total: number };
  /** measurements the model could not reach (outside its range), each with a message. */
  out_of_range: { key: MeasurementKey; message: string }[];
  /** where each girth was measured (metres), for comparing a garment's girth at the same place. */
  girth_planes: Partial<Record<MeasurementKey, GirthPlane>>;
}

export interface MadeBody {
  mesh: MeshData;
  skeleton: SkeletonData;
  /** 4 joints and weights per vertex. */
  skin: { joints: Uint8Array; weights: Float32Array };
  /** the rigged body as a GLB file, in the rest pose: what fitGarment takes as `body`. */
  glb: Uint8Array;
  report: BodyReport;
}

export interface MakeBodyOptions {
  /** Make the closest body even where a measurement is out of reach (listed in report.out_of_range) instead of throwing. */
  approximate?: boolean;
}

/**
 * Makes a body from measurements (see parseMeasurements for the keys). Throws a
 * MeasurementError naming the measurement when one is outside the model's range (unless
 * `approximate`).
 */
export function makeBodyWith(loaded: LoadedBodyModel, input: MeasurementInput, options: MakeBodyOptions = {}): MadeBody {
  const t0 = performance.now();
  const { model, setup } = loaded;
  const targets = parseMeasurements(input);
  const solved = solveBody(model, setup, targets);
  const t1 = performance.now();
  const outOfRange = solved.missed.map((key) => {
    const u = key === 'weight' ? 'kg' : 'cm';
    const given = targets.values[key]!, made = solved.measured[key];
    return {
      key,
      message: `${key} ${given.toFixed(1)} ${u} is outside what the body model can make with the other measurements ` +
        `(closest: ${made.toFixed(1)} ${u}, ${made < given ? 'too small' : 'too large'} by ${Math.abs(made - given).toFixed(1)} ${u})`,
    };
  });
  if (outOfRange.length && !options.approximate) throw new MeasurementError(outOfRange[0].message, outOfRange[0].key);

  const nv = model.vertexCount, nj = model.jointNames.length;
  const J = solved.shape.joints;
  const skeleton: SkeletonData = {
    names: model.jointNames.slice(),
    parents: Int32Array.from(model.parents),
    heads: Float64Array.from(J.subarray(0, 3 * nj)),
    tails: Float64Array.from(J.subarray(3 * nj, 6 * nj)),
  };
  const mesh: MeshData = { positions: Float64Array.from(solved.shape.positions), indices: Uint32Array.from(model.triangles) };
  const skin = { joints: Uint8Array.from(model.skinJoints), weights: Float32Array.from(model.skinWeights) };
  const planes: Partial<Record<MeasurementKey, GirthPlane>> = {};
  measureBody(model, setup, solved.shape, new Set(MEASUREMENT_KEYS), undefined, undefined, planes);
  const glb = writeGlb(mesh, {
    name: 'body', generator: 'garment-fit makeBody',
    copyright: 'CC0 1.0: derived from the MakeHuman/MPFB2 assets in PyPI anny 0.6.2',
    skin: { skeleton, joints: skin.joints, weights: skin.weights },
  });
  const t2 = performance.now();
  void nv;
  const rows: BodyMeasurementRow[] = MEASUREMENT_KEYS.map((key) => {
    const made = round(solved.measured[key]);
    const target = targets.values[key];
    const row: BodyMeasurementRow = { key, unit: key === 'weight' ? 'kg' : 'cm', made };
    if (target !== undefined) {
      row.target = round(target);
      row.error = round(solved.measured[key] - target);
      row.tolerance = TOLERANCE[key];
      row.within = Math.abs(solved.measured[key] - target) <= TOLERANCE[key];
    }
    return row;
  });
  return {
    mesh, skeleton, skin, glb,
    report: {
      units: { length: 'cm', weight: 'kg' }, density_kg_m3: BODY_DENSITY_KG_M3, measurements: rows,
      params: solved.params, iterations: solved.iterations,
      timings_ms: { solve: round(t1 - t0), glb: round(t2 - t1), total: round(t2 - t0) },
      out_of_range: outOfRange, girth_planes: planes,
    },
  };
}

const round = (v: number) => Math.round(v * 100) / 100;
