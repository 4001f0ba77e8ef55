// Reader for a fit's loading regions (docs/contracts.md, regions JSON): per body vertex, how
// much of the garment's load it carries. (The ease targets are core types: lib/ease_json.ts.)
import { InputError, type FileInput } from './types';

function text(input: FileInput): string {
  return typeof input === 'string' ? input : new TextDecoder().decode(input);
}

/** The JSON of a side input, or an InputError naming it. */
export function parseJson(input: FileInput, what: string): unknown {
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
