// Reader for the girth targets of the ease allowance (--ease, docs/contracts.md): the core's
// GirthTarget, so it lives above the core, not in io.
import type { GirthTarget } from '../core/core';
import { parseJson } from '../io/fit_inputs';
import { InputError, type FileInput } from '../io/types';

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
