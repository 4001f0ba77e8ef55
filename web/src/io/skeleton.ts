// Skeleton JSON (docs/contracts.md, skeleton JSON): {"units":"m","joints":[{"name","parent","position",
// ["tail"],["rotation"]}]}, parents before children. Also the tails rule shared with glTF skins.
import { InputError, type SkeletonData } from './types';
import { bounds } from './units';

/** Scale to metres of the unit names a skeleton file may declare (MakeHuman's own unit is the decimetre). */
const UNIT_SCALE: Record<string, number> = {
  m: 1, meter: 1, meters: 1, metre: 1, metres: 1,
  dm: 0.1, decimeter: 0.1, decimeters: 0.1, decimetre: 0.1, decimetres: 0.1,
  cm: 0.01, centimeter: 0.01, centimeters: 0.01, centimetre: 0.01, centimetres: 0.01,
  mm: 0.001, millimeter: 0.001, millimeters: 0.001, millimetre: 0.001, millimetres: 0.001,
};

/** SkeletonData.tailFrom values other than a joint index. */
export const TAIL_GIVEN = -1, TAIL_CONTINUES_PARENT = -2, TAIL_AT_HEAD = -3;

/**
 * Fills the tails that are not given (NaN in `tails`). A bone ends at the head of the child
 * that best continues it: its only child; among several, the one most aligned with the
 * incoming bone direction (parent head -> head; +Y for a root), ignoring children at the head
 * itself or closer than a quarter of the farthest child (face and jaw bones off a head joint).
 * On the MakeHuman rig this reproduces the stored tails of the spine, neck and wrists and,
 * on most bodies, the head (the mean of the children would miss chest-to-neck by 5 cm).
 * A leaf continues its parent's direction by the parent's length; a lone joint: tail = head.
 * Returns how each tail was found (SkeletonData.tailFrom), or undefined when all were given.
 */
export function fillTails(heads: Float64Array, parents: Int32Array, tails: Float64Array): Int32Array | undefined {
  const n = parents.length;
  const dist = (a: number, b: number) =>
    Math.hypot(heads[3 * a] - heads[3 * b], heads[3 * a + 1] - heads[3 * b + 1], heads[3 * a + 2] - heads[3 * b + 2]);
  const farthest = new Float64Array(n);
  for (let c = 0; c < n; c++) {
    const j = parents[c];
    if (j >= 0) farthest[j] = Math.max(farthest[j], dist(c, j));
  }
  const best = new Int32Array(n).fill(-1);
  const bestCos = new Float64Array(n).fill(-Infinity);
  for (let c = 0; c < n; c++) {
    const j = parents[c];
    if (j < 0 || !Number.isNaN(tails[3 * j])) continue;
    const len = dist(c, j);
    if (len < 1e-9 || len < 0.25 * farthest[j]) continue;
    const p = parents[j];
    let ux = 0, uy = 1, uz = 0;
    if (p >= 0) {
      const il = dist(j, p);
      if (il >= 1e-9) {
        ux = (heads[3 * j] - heads[3 * p]) / il; uy = (heads[3 * j + 1] - heads[3 * p + 1]) / il; uz = (heads[3 * j + 2] - heads[3 * p + 2]) / il;
      }
    }
    const cos = ((heads[3 * c] - heads[3 * j]) * ux + (heads[3 * c + 1] - heads[3 * j + 1]) * uy + (heads[3 * c + 2] - heads[3 * j + 2]) * uz) / len;
    if (cos > bestCos[j] + 1e-12) { bestCos[j] = cos; best[j] = c; }
  }
  let from: Int32Array | undefined;
  for (let j = 0; j < n; j++) {
    if (!Number.isNaN(tails[3 * j])) continue;
    from ??= new Int32Array(n).fill(TAIL_GIVEN);
    from[j] = best[j] >= 0 ? best[j] : parents[j] >= 0 ? TAIL_CONTINUES_PARENT : TAIL_AT_HEAD;
    deriveTail(heads, parents, tails, j, from[j]);
  }
  return from;
}

/** Tail of joint j by a fillTails rule, from `heads`. */
function deriveTail(heads: Float64Array, parents: Int32Array, tails: Float64Array, j: number, rule: number): void {
  const p = parents[j];
  for (let k = 0; k < 3; k++) {
    if (rule >= 0) tails[3 * j + k] = heads[3 * rule + k];
    else if (rule === TAIL_CONTINUES_PARENT && p >= 0) tails[3 * j + k] = 2 * heads[3 * j + k] - heads[3 * p + k];
    else tails[3 * j + k] = heads[3 * j + k];
  }
}

function isNumberArray(v: unknown, len: number): v is number[] {
  return Array.isArray(v) && v.length === len && v.every((x) => typeof x === 'number');
}

/**
 * Parses a skeleton JSON file; positions are converted to metres from the declared `units`
 * (m, dm, cm, mm; metres when absent). Throws InputError for bad JSON, a missing or empty
 * joints array, bad fields, parents out of range or not before their child, duplicate names.
 */
export function parseSkeletonJson(text: string, name: string): SkeletonData {
  let doc: unknown;
  try {
    doc = JSON.parse(text);
  } catch (e) {
    throw new InputError(`${name} is not valid JSON (${e instanceof Error ? e.message : String(e)})`);
  }
  if (typeof doc !== 'object' || doc === null || Array.isArray(doc)) {
    throw new InputError(`${name}: expected a JSON object with a "joints" array`);
  }
  const obj = doc as Record<string, unknown>;
  let scale = 1;
  if (obj.units !== undefined) {
    const u = typeof obj.units === 'string' ? UNIT_SCALE[obj.units.trim().toLowerCase()] : undefined;
    if (u === undefined) throw new InputError(`${name}: units ${JSON.stringify(obj.units)} is not one of "m", "dm", "cm", "mm"`);
    scale = u;
  }
  const joints = obj.joints;
  if (!Array.isArray(joints)) throw new InputError(`${name} has no "joints" array`);
  const n = joints.length;
  if (n === 0) throw new InputError(`${name}: the "joints" array is empty`);

  const names: string[] = [];
  const parents = new Int32Array(n);
  const heads = new Float64Array(3 * n);
  const tails = new Float64Array(3 * n).fill(NaN);
  let rotations: Float64Array | undefined;
  const seen = new Map<string, number>();
  for (let j = 0; j < n; j++) {
    const jt = joints[j] as Record<string, unknown>;
    const where = `${name}: joint ${j}`;
    if (typeof jt !== 'object' || jt === null || Array.isArray(jt)) throw new InputError(`${where} is not an object`);
    if (typeof jt.name !== 'string' || jt.name === '') throw new InputError(`${where} has no "name" string`);
    const jn = jt.name;
    const dup = seen.get(jn);
    if (dup !== undefined) throw new InputError(`${name}: joints ${dup} and ${j} are both named '${jn}'`);
    seen.set(jn, j);
    names.push(jn);
    const p = jt.parent === undefined || jt.parent === null ? -1 : jt.parent;
    if (typeof p !== 'number' || !Number.isInteger(p)) throw new InputError(`${where} '${jn}': "parent" must be an integer joint index or -1`);
    if (p < -1 || p >= n) throw new InputError(`${where} '${jn}': parent ${p} is out of range (${n} joints)`);
    if (p === j) throw new InputError(`${where} '${jn}' is its own parent`);
    if (p > j) {
      // Either a cycle or just an order problem: say which.
      let q = p;
      for (let steps = 0; q >= 0 && steps <= n; steps++) {
        if (q === j) throw new InputError(`${where} '${jn}': the parents form a cycle`);
        const next = (joints[q] as Record<string, unknown> | null)?.parent;
        q = typeof next === 'number' && Number.isInteger(next) && next >= -1 && next < n ? next : -1;
      }
      throw new InputError(`${where} '${jn}': parent ${p} comes after it (parents must come before their children)`);
    }
    parents[j] = p;
    if (!isNumberArray(jt.position, 3)) throw new InputError(`${where} '${jn}': "position" must be an array of 3 numbers`);
    if (!jt.position.every(Number.isFinite)) throw new InputError(`${where} '${jn}': "position" has a non-finite value`);
    for (let k = 0; k < 3; k++) heads[3 * j + k] = jt.position[k] * scale;
    if (jt.tail !== undefined && jt.tail !== null) {
      if (!isNumberArray(jt.tail, 3) || !jt.tail.every(Number.isFinite)) throw new InputError(`${where} '${jn}': "tail" must be an array of 3 finite numbers`);
      for (let k = 0; k < 3; k++) tails[3 * j + k] = jt.tail[k] * scale;
    }
    if (jt.rotation !== undefined && jt.rotation !== null) {
      const r = jt.rotation;
      if (!isNumberArray(r, 4) || !r.every(Number.isFinite)) throw new InputError(`${where} '${jn}': "rotation" must be a quaternion [x, y, z, w] of finite numbers`);
      const len = Math.hypot(r[0], r[1], r[2], r[3]);
      if (len < 1e-9) throw new InputError(`${where} '${jn}': "rotation" is a zero quaternion`);
      if (!rotations) {
        rotations = new Float64Array(4 * n);
        for (let q = 0; q < n; q++) rotations[4 * q + 3] = 1; // joints without one: identity
      }
      for (let k = 0; k < 4; k++) rotations[4 * j + k] = r[k] / len;
    }
  }
  const tailFrom = fillTails(heads, parents, tails);
  const skel: SkeletonData = { names, parents, heads, tails };
  if (tailFrom) skel.tailFrom = tailFrom;
  if (rotations) skel.rotations = rotations;
  return skel;
}

/** Writes the skeleton JSON format (metres), one joint per line. `extra` fields go to the top level. */
export function skeletonToJson(skel: SkeletonData, extra: Record<string, unknown> = {}): string {
  const n = skel.names.length;
  const vec = (a: Float64Array, j: number, d: number) => `[${Array.from(a.subarray(d * j, d * j + d)).join(', ')}]`;
  const lines: string[] = [];
  for (let j = 0; j < n; j++) {
    let s = `{"name": ${JSON.stringify(skel.names[j])}, "parent": ${skel.parents[j]}, "position": ${vec(skel.heads, j, 3)}, "tail": ${vec(skel.tails, j, 3)}`;
    if (skel.rotations) s += `, "rotation": ${vec(skel.rotations, j, 4)}`;
    lines.push(s + '}');
  }
  const head: string[] = ['"units": "m"'];
  for (const [k, v] of Object.entries(extra)) {
    if (k === 'units' || k === 'joints') continue;
    head.push(`${JSON.stringify(k)}: ${JSON.stringify(v)}`);
  }
  return `{\n  ${head.join(',\n  ')},\n  "joints": [\n    ${lines.join(',\n    ')}\n  ]\n}\n`;
}

/**
 * Checks that the garment skeleton S_G and the body skeleton S_H describe the same rig
 * (same joint count, same names in the same order); throws InputError otherwise.
 * Parents must match too, since the fit maps each bone of S_G onto the same bone of S_H.
 * Returns the two with their tails made comparable: a bone turns by the angle between its two
 * tails, so a tail one side had to guess (a glTF skin has no tails) is found the same way on
 * the other side, from its heads; a given tail against a guessed one would turn the bone by
 * whatever the guess missed (26 cm at MakeHuman's breast bones). The inputs are not changed.
 */
export function matchSkeletons(garment: SkeletonData, body: SkeletonData): { garment: SkeletonData; body: SkeletonData } {
  const n = garment.names.length, m = body.names.length;
  if (n !== m) throw new InputError(`garment skeleton has ${n} joints, body skeleton has ${m}`);
  for (let j = 0; j < n; j++) {
    if (garment.names[j] !== body.names[j]) {
      throw new InputError(`joint ${j} is '${garment.names[j]}' in the garment skeleton but '${body.names[j]}' in the body's`);
    }
  }
  for (let j = 0; j < n; j++) {
    if (garment.parents[j] !== body.parents[j]) {
      const pn = (s: SkeletonData) => (s.parents[j] >= 0 ? `'${s.names[s.parents[j]]}'` : 'none');
      throw new InputError(`joint ${j} '${garment.names[j]}' has parent ${pn(garment)} in the garment skeleton but ${pn(body)} in the body's`);
    }
  }
  let gTails: Float64Array | undefined, bTails: Float64Array | undefined;
  for (let j = 0; j < n; j++) {
    const g = garment.tailFrom?.[j] ?? TAIL_GIVEN, b = body.tailFrom?.[j] ?? TAIL_GIVEN;
    if (b !== TAIL_GIVEN && g !== b) deriveTail(garment.heads, garment.parents, gTails ??= garment.tails.slice(), j, b);
    else if (g !== TAIL_GIVEN && b === TAIL_GIVEN) deriveTail(body.heads, body.parents, bTails ??= body.tails.slice(), j, g);
  }
  return {
    garment: gTails ? { ...garment, tails: gTails } : garment,
    body: bTails ? { ...body, tails: bTails } : body,
  };
}

/**
 * Checks that a skeleton belongs to the body mesh (same units, same place, same up axis):
 * its height is within 0.2-2 times the body's and at least 90 % of its joints lie in the
 * body's bounding box grown by a tenth of its size. Throws InputError otherwise, saying when
 * the body would fit the skeleton turned from Z-up to Y-up. A mismatch would only surface
 * later as a vaguer error or a garment pulled apart.
 */
export function checkSkeletonFitsBody(s: SkeletonData, body: Float64Array, what: string): void {
  const n = s.names.length;
  if (n < 2) return;
  const [lo, hi] = bounds(body), [slo, shi] = bounds(s.heads);
  const h = hi[1] - lo[1], sh = shi[1] - slo[1];
  const inBox = (x: number, y: number, z: number) => {
    const p = [x, y, z];
    return p.every((v, k) => Math.abs(v - (lo[k] + hi[k]) / 2) <= 0.6 * (hi[k] - lo[k]) + 1e-6);
  };
  const inside = (turn: boolean) => {
    let count = 0;
    for (let j = 0; j < n; j++) {
      const [x, y, z] = s.heads.subarray(3 * j, 3 * j + 3);
      count += +(turn ? inBox(x, -z, y) : inBox(x, y, z)); // Y-up joint (x, y, z) in a Z-up body
    }
    return count;
  };
  const fits = inside(false);
  if (sh <= 2 * h && sh >= 0.2 * h && fits >= 0.9 * n) return;
  const zUp = inside(true) >= 0.9 * n ? ': the body is Z-up, garment-fit takes +Y up (turn it by -90 degrees about X)' : '';
  if (zUp || sh > 2 * h || sh < 0.2 * h) {
    throw new InputError(`${what}: the skeleton is ${sh.toFixed(2)} m tall but the body ${h.toFixed(2)} m${zUp || ': they do not belong together (or use other units)'}`);
  }
  throw new InputError(`${what}: ${n - fits} of ${n} skeleton joints lie outside the body: the skeleton belongs to another body or another place`);
}
