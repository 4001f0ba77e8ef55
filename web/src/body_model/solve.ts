// Body parameters from measurements: damped Gauss-Newton (Levenberg-Marquardt) on the measured
// values, with priors that keep the body plausible (each slider pulled weakly to its default).
// Jacobians by finite differences: the macro sliders by re-evaluating the body, the local
// targets (linear) by adding the target, each measured at the landmarks and levels found at the
// current iterate (measureBody with a cache), so one step costs a few full measurements.
import { type BodyModel, type BodyParams, type BodyShape, type BodyTarget, addTarget, defaultParams, evaluateBody, targetWeights } from './model';
import { type MeasureCache, type MeasureSetup, type MeasurementKey, type Measurements, MEASUREMENT_KEYS, measureBody } from './measure';

/** What a shopper gives: cm (or _in), kg (or _lb), gender 0 (female) .. 1 (male), age in years. */
export type MeasurementInput = Record<string, number | string | undefined>;

export class MeasurementError extends Error {
  constructor(message: string, readonly key?: string) {
    super(message);
    this.name = 'MeasurementError';
  }
}

/** Plausible ranges of the inputs (cm, kg): outside them the model cannot make a body. */
export const INPUT_RANGES: Record<MeasurementKey, [number, number]> = {
  height: [145, 205], weight: [38, 150], bust: [70, 145], underbust: [60, 130], waist: [55, 140],
  hips: [75, 150], inseam: [60, 100], shoulder: [30, 52], arm: [45, 72], neck: [27, 50],
  thigh: [40, 80], upper_arm: [20, 45],
};

export interface BodyTargets {
  values: Partial<Measurements>;
  gender: number;
  age_years: number;
}

const ALIASES: Record<string, MeasurementKey> = { chest: 'bust' };

/** Reads {height_cm, bust_in, weight_lb, gender, age_years, ...} into cm / kg, rejecting unknown keys. */
export function parseMeasurements(input: MeasurementInput): BodyTargets {
  const values: Partial<Measurements> = {};
  let gender = 0.5, age = 25;
  for (const [rawKey, raw] of Object.entries(input)) {
    if (raw === undefined || raw === null || raw === '') continue;
    const v = typeof raw === 'string' ? Number(raw) : raw;
    if (typeof v !== 'number' || !Number.isFinite(v)) throw new MeasurementError(`${rawKey}: ${JSON.stringify(raw)} is not a number`, rawKey);
    if (rawKey === 'gender') {
      if (v < 0 || v > 1) throw new MeasurementError(`gender ${v} is outside 0 (female) .. 1 (male)`, 'gender');
      gender = v; continue;
    }
    if (rawKey === 'age_years' || rawKey === 'age') {
      if (v < 18 || v > 90) throw new MeasurementError(`age_years ${v} is outside the model's range (18 .. 90: it is built for adults)`, 'age_years');
      age = v; continue;
    }
    const m = /^(.*)_(cm|in|mm|m|kg|lb)$/.exec(rawKey);
    const name = m ? (ALIASES[m[1]] ?? m[1]) : '';
    if (!m || !(MEASUREMENT_KEYS as readonly string[]).includes(name)) {
      throw new MeasurementError(`unknown measurement '${rawKey}' (expected one of ${MEASUREMENT_KEYS.map((k) => k === 'weight' ? 'weight_kg' : `${k}_cm`).join(', ')}, chest_cm, their _in/_lb variants, gender, age_years)`, rawKey);
    }
    const key = name as MeasurementKey;
    const unit = m[2];
    if ((key === 'weight') !== (unit === 'kg' || unit === 'lb')) throw new MeasurementError(`${rawKey}: ${key === 'weight' ? 'weight is in kg or lb' : 'lengths are in cm, mm, m or in'}`, rawKey);
    const scale = { cm: 1, mm: 0.1, m: 100, in: 2.54, kg: 1, lb: 0.45359237 }[unit]!;
    if (values[key] !== undefined) throw new MeasurementError(`${key} is given twice`, rawKey);
    const value = v * scale;
    const [lo, hi] = INPUT_RANGES[key];
    if (value < lo || value > hi) {
      const u = key === 'weight' ? 'kg' : 'cm';
      throw new MeasurementError(`${rawKey} ${v} (${value.toFixed(1)} ${u}) is outside the model's range (${lo} .. ${hi} ${u})`, rawKey);
    }
    values[key] = value;
  }
  return { values, gender, age_years: age };
}

/** Which local targets a measurement moves (the macro sliders move all of them). */
const LOCAL_FOR: Record<MeasurementKey, string[]> = {
  height: [], weight: [], bust: ['bust'], underbust: ['underbust'], waist: ['waist', 'stomach'],
  hips: ['hips', 'buttocks', 'hip_width'], inseam: ['upperleg_length', 'lowerleg_length'], shoulder: ['shoulder'],
  arm: ['upperarm_length', 'lowerarm_length'], neck: ['neck'], thigh: ['thigh'], upper_arm: ['upperarm'],
};

/** Tolerances the solve works to (cm, kg), and what is reported as reached. */
export const TOLERANCE: Record<MeasurementKey, number> = {
  height: 0.5, weight: 2, bust: 1, underbust: 1, waist: 1, hips: 1, inseam: 1, shoulder: 1, arm: 1, neck: 1, thigh: 1, upper_arm: 1,
};

interface Var { kind: 'macro' | 'local'; name: string; lo: number; hi: number; prior: number; sigma: number }

function getVar(p: BodyParams, v: Var): number {
  return v.kind === 'local' ? (p.local[v.name] ?? 0) : (p as unknown as Record<string, number>)[v.name];
}
function setVar(p: BodyParams, v: Var, x: number): void {
  if (v.kind === 'local') p.local[v.name] = x;
  else (p as unknown as Record<string, number>)[v.name] = x;
}
const copyParams = (p: BodyParams): BodyParams => ({ ...p, local: { ...p.local } });

export interface SolveResult {
  params: BodyParams;
  shape: BodyShape;
  measured: Measurements;
  iterations: number;
  /** measurements given that the body misses by more than TOLERANCE. */
  missed: MeasurementKey[];
}

/**
 * Finds the body parameters whose measurements match `targets` (least squares, weighted by the
 * tolerances, plus priors). Every measurement of the result is in `measured`.
 */
export function solveBody(model: BodyModel, setup: MeasureSetup, targets: BodyTargets, maxIterations = 14): SolveResult {
  const keys = MEASUREMENT_KEYS.filter((k) => targets.values[k] !== undefined);
  const which = new Set<MeasurementKey>(keys);
  const vars: Var[] = [
    { kind: 'macro', name: 'weight', lo: 0, hi: 1, prior: 0.5, sigma: 0.6 },
    { kind: 'macro', name: 'muscle', lo: 0, hi: 1, prior: 0.5, sigma: 0.6 },
    { kind: 'macro', name: 'height', lo: 0.2, hi: 0.8, prior: 0.5, sigma: 0.3 },
    { kind: 'macro', name: 'scale', lo: 0.8, hi: 1.25, prior: 1, sigma: 0.2 },
  ];
  if (targets.gender < 1) vars.push({ kind: 'macro', name: 'cup', lo: 0, hi: 1, prior: 0.5, sigma: 0.6 });
  for (const k of keys) for (const name of LOCAL_FOR[k]) vars.push({ kind: 'local', name, lo: -1, hi: 1, prior: 0, sigma: 0.6 });
  const nvar = vars.length;
  const sigmaM = (k: MeasurementKey) => TOLERANCE[k] * 0.15;

  let params = defaultParams();
  params.gender = targets.gender;
  params.age_years = targets.age_years;
  // Start from a stature near the target: the scale, so that the first steps are about shape.
  if (targets.values.height !== undefined) {
    const h0 = measureBody(model, setup, evaluateBody(model, params), new Set(['height'])).height!;
    params.scale = Math.min(1.25, Math.max(0.8, targets.values.height / h0));
  }
  const residuals = (meas: Partial<Measurements>, p: BodyParams): Float64Array => {
    const r = new Float64Array(keys.length + nvar);
    keys.forEach((k, i) => { r[i] = (meas[k]! - targets.values[k]!) / sigmaM(k); });
    vars.forEach((v, j) => { r[keys.length + j] = (getVar(p, v) - v.prior) / v.sigma; });
    return r;
  };
  const cost = (r: Float64Array) => { let s = 0; for (const x of r) s += x * x; return s; };

  // Unscaled, unfloored positions of the current parameters (for the local targets' differences).
  const raw = (p: BodyParams): BodyShape => evaluateBody(model, { ...p, scale: 1 }, undefined);
  let shape = evaluateBody(model, params);
  let fill: MeasureCache = { waistFraction: 0, hipFraction: 0, edges: {} };
  let meas = measureBody(model, setup, shape, which, undefined, fill);
  let r = residuals(meas, params);
  let c = cost(r);
  let lambda = 1e-2;
  let it = 0;
  for (; it < maxIterations; it++) {
    // Jacobian of the measurements (rows keys) by the variables.
    const J = new Float64Array(keys.length * nvar);
    const base = raw(params);
    const w0 = targetWeights(params);
    for (let j = 0; j < nvar; j++) {
      const v = vars[j];
      const x = getVar(params, v);
      let h = v.name === 'scale' ? 0.01 : 0.02;
      if (x + h > v.hi) h = -h;
      // Each difference is taken on the unscaled body, changed in place and restored: the
      // measurements scale with the body (measureBody's scale) and do not depend on the floor.
      let m2: Partial<Measurements>;
      const p2 = copyParams(params);
      setVar(p2, v, x + h);
      if (v.name === 'scale') {
        m2 = measureBody(model, setup, base, which, fill, undefined, undefined, x + h);
      } else {
        const incr = x > 0 || (x === 0 && h > 0);
        const changes: [BodyTarget, number][] = [];
        if (v.kind === 'local' && (incr ? x + h >= 0 : x + h <= 0)) {
          changes.push([model.targets.get(`local/${v.name}-${incr ? 'incr' : 'decr'}`)!, incr ? h : -h]);
        } else {
          const w2 = targetWeights(p2);
          for (const [name, w] of w2) { const d = w - (w0.get(name) ?? 0); if (d !== 0) changes.push([model.targets.get(name)!, d]); }
          for (const [name, w] of w0) if (!w2.has(name)) changes.push([model.targets.get(name)!, -w]);
        }
        for (const [t, d] of changes) addTarget(base.positions, base.joints, t, d);
        m2 = measureBody(model, setup, base, which, fill, undefined, undefined, params.scale);
        for (const [t, d] of changes) addTarget(base.positions, base.joints, t, -d);
      }
      keys.forEach((k, i) => { J[i * nvar + j] = (m2[k]! - meas[k]!) / h / sigmaM(k); });
    }
    // Normal equations of the measurement rows and the prior rows (diagonal 1/sigma).
    let improved = false;
    for (let tries = 0; tries < 6 && !improved; tries++) {
      const A = new Float64Array(nvar * nvar), g = new Float64Array(nvar);
      for (let a = 0; a < nvar; a++) {
        for (let b = 0; b < nvar; b++) {
          let s = 0;
          for (let i = 0; i < keys.length; i++) s += J[i * nvar + a] * J[i * nvar + b];
          A[a * nvar + b] = s;
        }
        A[a * nvar + a] += 1 / (vars[a].sigma * vars[a].sigma);
        let s = 0;
        for (let i = 0; i < keys.length; i++) s += J[i * nvar + a] * r[i];
        g[a] = s + r[keys.length + a] / vars[a].sigma;
      }
      for (let a = 0; a < nvar; a++) A[a * nvar + a] *= 1 + lambda;
      const step = solveDense(A, g, nvar);
      const p2 = copyParams(params);
      vars.forEach((v, j) => setVar(p2, v, Math.min(v.hi, Math.max(v.lo, getVar(params, v) - step[j]))));
      const shape2 = evaluateBody(model, p2);
      const fill2: MeasureCache = { waistFraction: 0, hipFraction: 0, edges: {} };
      const meas2 = measureBody(model, setup, shape2, which, undefined, fill2);
      const r2 = residuals(meas2, p2);
      const c2 = cost(r2);
      if (c2 < c) {
        improved = true;
        const done = c - c2 < 1e-4 * c;
        params = p2; shape = shape2; meas = meas2; r = r2; c = c2; fill = fill2;
        lambda = Math.max(1e-4, lambda / 4);
        if (done) { it = maxIterations; break; }
      } else {
        lambda *= 8;
      }
    }
    if (!improved) break;
    if (keys.every((k) => Math.abs(meas[k]! - targets.values[k]!) < TOLERANCE[k] * 0.3)) break;
  }
  const measured = measureBody(model, setup, shape, new Set(MEASUREMENT_KEYS)) as Measurements;
  for (const k of keys) measured[k] = meas[k]!; // the same numbers (the cache-free measure is the same)
  const missed = keys.filter((k) => Math.abs(measured[k] - targets.values[k]!) > TOLERANCE[k]);
  return { params, shape, measured, iterations: it, missed };
}

/** Solves A x = b for a symmetric positive definite A (n x n, row-major), Cholesky. */
function solveDense(A: Float64Array, b: Float64Array, n: number): Float64Array {
  const L = new Float64Array(n * n);
  for (let i = 0; i < n; i++) {
    for (let j = 0; j <= i; j++) {
      let s = A[i * n + j];
      for (let k = 0; k < j; k++) s -= L[i * n + k] * L[j * n + k];
      L[i * n + j] = i === j ? Math.sqrt(Math.max(s, 1e-12)) : s / L[j * n + j];
    }
  }
  const y = new Float64Array(n);
  for (let i = 0; i < n; i++) { let s = b[i]; for (let k = 0; k < i; k++) s -= L[i * n + k] * y[k]; y[i] = s / L[i * n + i]; }
  const x = new Float64Array(n);
  for (let i = n - 1; i >= 0; i--) { let s = y[i]; for (let k = i + 1; k < n; k++) s -= L[k * n + i] * x[k]; x[i] = s / L[i * n + i]; }
  return x;
}

export { targetWeights };
