// Readers for the fit's side inputs: loading regions (DESIGN.md "Regions JSON") and girth
// targets for the ease allowance (--ease).
import type { GirthTarget } from '../core/core';
import { InputError, type FileInput } from './types';

function text(input: FileInput): string {
  return typeof input === 'string' ? input : new TextDecoder().decode(input);
}

function parseJson(input: FileInput, what: string): unknown {
  try {
    return JSON.parse(text(input));
  } catch (e) {
    throw new InputError(`${what} is not valid JSON (${(e as Error).message})`);
  }
}

/**
 * Per-body-vertex loading coefficients from {"regions": {name: {"vertices": [...], "t": [...]}}}
 * (t optional, 1 if absent; overlapping regions take the maximum) or from a plain array of
 * bodyVertices numbers in [0, 1].
 */
export function parseRegionsJson(input: FileInput, bodyVertices: number, what: string): Float64Array {
  const json = parseJson(input, what);
  const t = new Float64Array(bodyVertices);
  if (Array.isArray(json)) {
    if (json.length !== bodyVertices) throw new InputError(`${what} has ${json.length} values, the body has ${bodyVertices} vertices`);
    json.forEach((v, i) => {
      if (typeof v !== 'number' || !(v >= 0 && v <= 1)) throw new InputError(`${what}: value ${i} is not a number in [0, 1]`);
      t[i] = v;
    });
    return t;
  }
  const regions = (json as { regions?: unknown })?.regions;
  if (!regions || typeof regions !== 'object') throw new InputError(`${what} has no "regions" object`);
  for (const [name, r] of Object.entries(regions as Record<string, unknown>)) {
    const { vertices, t: weights } = (r ?? {}) as { vertices?: unknown; t?: unknown };
    if (!Array.isArray(vertices)) throw new InputError(`${what}: region '${name}' has no "vertices" list`);
    if (weights !== undefined && (!Array.isArray(weights) || weights.length !== vertices.length))
      throw new InputError(`${what}: region '${name}' has ${Array.isArray(weights) ? weights.length : 'no'} t values for ${vertices.length} vertices`);
    vertices.forEach((v, k) => {
      if (!Number.isInteger(v) || v < 0 || v >= bodyVertices)
        throw new InputError(`${what}: region '${name}' names vertex ${v}, the body has ${bodyVertices} vertices (0..${bodyVertices - 1})`);
      const w = weights ? (weights as unknown[])[k] : 1;
      if (typeof w !== 'number' || !(w >= 0 && w <= 1)) throw new InputError(`${what}: region '${name}' has t = ${w} outside [0, 1]`);
      t[v] = Math.max(t[v], w);
    });
  }
  return t;
}

function vec3(v: unknown, what: string): [number, number, number] {
  if (!Array.isArray(v) || v.length !== 3 || !v.every((x) => typeof x === 'number' && Number.isFinite(x)))
    throw new InputError(`${what} must be an array of 3 finite numbers`);
  return [v[0], v[1], v[2]];
}

/**
 * Girth targets: {"girths": [{"point": [x,y,z], "normal": [x,y,z], "ease_cm": 4}]} or a bare list;
 * each girth gives one of ease_cm (over the body's girth in the same plane), length_cm, or
 * control_points (16 points [x,y,z], metres). Positions in metres.
 */
export function parseEaseJson(input: FileInput, what: string): GirthTarget[] {
  const json = parseJson(input, what);
  const list = Array.isArray(json) ? json : (json as { girths?: unknown })?.girths;
  if (!Array.isArray(list) || list.length === 0) throw new InputError(`${what} has no girths (expected {"girths": [...]})`);
  return list.map((g, i): GirthTarget => {
    const w = `${what}: girth ${i}`;
    const o = (g ?? {}) as Record<string, unknown>;
    const plane = { point: vec3(o.point, `${w} "point"`), normal: vec3(o.normal, `${w} "normal"`) };
    if (Math.hypot(...plane.normal) < 1e-12) throw new InputError(`${w} has a zero normal`);
    if (typeof o.ease_cm === 'number' && Number.isFinite(o.ease_cm)) return { plane, kind: 'ease', value_m: o.ease_cm / 100 };
    if (typeof o.length_cm === 'number' && o.length_cm > 0) return { plane, kind: 'length', value_m: o.length_cm / 100 };
    if (Array.isArray(o.control_points)) {
      const pts = o.control_points.map((p, k) => vec3(p, `${w} control point ${k}`));
      if (pts.length !== 16) throw new InputError(`${w} has ${pts.length} control points, expected 16`);
      return { plane, kind: 'control_points', control: Float64Array.from(pts.flat()) };
    }
    throw new InputError(`${w} needs "ease_cm", "length_cm" or "control_points"`);
  });
}
