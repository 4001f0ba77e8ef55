// The parametric body: the hm08 base mesh plus weighted MakeHuman targets, read from the asset
// that scripts/body_model/make_body_model.py writes (public/body_model/hm08_body_model.bin.gz).
// body = base + sum(weight x target); joints = base joints + sum(weight x joint offset), which is
// where MakeHuman places them on the morphed mesh (means of vertex groups, linear in the mesh).

/** One target: sparse vertex offsets (metres) and the offsets of the 2 x 36 joint ends. */
export interface BodyTarget {
  name: string;
  indices: Uint32Array;
  /** 3 per entry of indices, xyz interleaved. */
  deltas: Float32Array;
  /** heads then tails, 3 per joint end. */
  joints: Float32Array;
}

export interface BodyModel {
  vertexCount: number;
  /** xyz per vertex, metres, MakeHuman's frame (+Y up, facing +Z), not yet on the floor. */
  base: Float64Array;
  /** 3 per triangle, each quad split 0-1-2 / 0-2-3 (as the demo bodies). */
  triangles: Uint32Array;
  /** unique edges of the quads, 2 per edge. */
  edges: Uint32Array;
  jointNames: string[];
  parents: Int32Array;
  /** heads then tails of the joints, 3 per point. */
  baseJoints: Float64Array;
  /** 4 per vertex, largest first. */
  skinJoints: Uint8Array;
  /** 4 per vertex, summing to 1. */
  skinWeights: Float32Array;
  targets: Map<string, BodyTarget>;
  /** slider name -> [decr target, incr target] of the local body targets. */
  localSliders: string[];
  landmarks: { bust_point_l: number; underbust_l: number; crotch: number; acromion_l: number; acromion_r: number };
  source: string;
}

/** The body's shape: MakeHuman's sliders (0..1, 0.5 the default) and the local targets (-1..1). */
export interface BodyParams {
  /** 0 female .. 1 male. */
  gender: number;
  /** 25..90 (younger ages use the 25-year targets). */
  age_years: number;
  weight: number;
  muscle: number;
  height: number;
  /** breast size (women; its weight is the female share of gender). */
  cup: number;
  /** uniform scale applied after the targets (1 = none). */
  scale: number;
  /** local targets by slider name (see BodyModel.localSliders), -1..1, 0 = none. */
  local: Record<string, number>;
}

export function defaultParams(): BodyParams {
  return { gender: 0.5, age_years: 25, weight: 0.5, muscle: 0.5, height: 0.5, cup: 0.5, scale: 1, local: {} };
}

/**
 * The asset's bytes from the gzipped file it is stored as (hm08_body_model.bin.gz); bytes
 * already inflated (a server that sent the file with Content-Encoding: gzip) pass through.
 */
export async function inflateBodyModel(bytes: Uint8Array): Promise<Uint8Array> {
  if (bytes[0] !== 0x1f || bytes[1] !== 0x8b) return bytes;
  const inflated = new Blob([bytes as BlobPart]).stream().pipeThrough(new DecompressionStream('gzip'));
  return new Uint8Array(await new Response(inflated).arrayBuffer());
}

/** Reads the asset (the inflated bytes of hm08_body_model.bin.gz). */
export function readBodyModel(input: Uint8Array): BodyModel {
  // A plain copy: Node's Buffer.slice() returns views, and the blocks below are copied out.
  const bytes = new Uint8Array(input.byteLength);
  bytes.set(input);
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (bytes.length < 12 || String.fromCharCode(bytes[0], bytes[1], bytes[2], bytes[3]) !== 'GFBM') {
    throw new Error('body model: not a garment-fit body model file (GFBM)');
  }
  const version = dv.getUint32(4, true), jsonLen = dv.getUint32(8, true);
  if (version !== 1) throw new Error(`body model: version ${version}, expected 1`);
  const header = JSON.parse(new TextDecoder().decode(bytes.subarray(12, 12 + jsonLen)));
  const bin = 12 + jsonLen;
  // Copy each block out: its offset may not be aligned for a typed-array view of the file.
  const i16 = (off: number, n: number) => new Int16Array(bytes.slice(bin + off, bin + off + 2 * n).buffer);
  const u16 = (off: number, n: number) => new Uint16Array(bytes.slice(bin + off, bin + off + 2 * n).buffer);
  const f32 = (off: number, n: number) => new Float32Array(bytes.slice(bin + off, bin + off + 4 * n).buffer);
  const u8 = (off: number, n: number) => bytes.slice(bin + off, bin + off + n);
  const nv: number = header.vertices;
  const qb = i16(header.base.offset, 3 * nv);
  const base = new Float64Array(3 * nv);
  for (let i = 0; i < base.length; i++) base[i] = qb[i] * header.base.step;
  const nq: number = header.quads.count;
  const quads = u16(header.quads.offset, 4 * nq);
  const triangles = new Uint32Array(6 * nq);
  for (let q = 0; q < nq; q++) {
    const a = quads[4 * q], b = quads[4 * q + 1], c = quads[4 * q + 2], d = quads[4 * q + 3];
    triangles.set([a, b, c, a, c, d], 6 * q);
  }
  const edgeSet = new Set<number>();
  const edgeList: number[] = [];
  for (let q = 0; q < nq; q++) {
    for (let k = 0; k < 4; k++) {
      const a = quads[4 * q + k], b = quads[4 * q + ((k + 1) % 4)];
      const key = a < b ? a * nv + b : b * nv + a;
      if (!edgeSet.has(key)) { edgeSet.add(key); edgeList.push(Math.min(a, b), Math.max(a, b)); }
    }
  }
  const skinJoints = u8(header.skin.joints, 4 * nv);
  const w8 = u8(header.skin.weights, 4 * nv);
  const skinWeights = new Float32Array(4 * nv);
  for (let i = 0; i < w8.length; i++) skinWeights[i] = w8[i] / 255;
  const nj: number = header.joints.names.length;
  const targets = new Map<string, BodyTarget>();
  for (const t of header.targets) {
    const gaps = u16(t.indices, t.count);
    const indices = new Uint32Array(t.count);
    let at = -1;
    for (let i = 0; i < t.count; i++) { at += gaps[i]; indices[i] = at; }
    const planes = i16(t.deltas, 3 * t.count);
    const deltas = new Float32Array(3 * t.count);
    for (let i = 0; i < t.count; i++) {
      for (let k = 0; k < 3; k++) deltas[3 * i + k] = planes[k * t.count + i] * t.step;
    }
    targets.set(t.name, { name: t.name, indices, deltas, joints: f32(t.joints, 6 * nj) });
  }
  return {
    vertexCount: nv, base, triangles, edges: Uint32Array.from(edgeList),
    jointNames: header.joints.names, parents: Int32Array.from(header.joints.parents),
    baseJoints: Float64Array.from(header.joints.base), skinJoints, skinWeights, targets,
    localSliders: Object.keys(header.local), landmarks: header.landmarks, source: header.source,
  };
}

function twoSided(v: number, low: string, mid: string, high: string): [string, number][] {
  if (v < 0.5) return [[low, 1 - v / 0.5], [mid, v / 0.5]];
  return [[mid, 1 - (v - 0.5) / 0.5], [high, (v - 0.5) / 0.5]];
}

const clamp01 = (v: number) => Math.min(1, Math.max(0, v));

/** The weight of every target that a set of parameters uses (MakeHuman 1.x macro modifiers). */
export function targetWeights(p: BodyParams): Map<string, number> {
  const out = new Map<string, number>();
  const add = (name: string, w: number) => { if (w > 1e-9) out.set(name, (out.get(name) ?? 0) + w); };
  const g = clamp01(p.gender);
  const genders: [string, number][] = [['female', 1 - g], ['male', g]];
  const t = clamp01((p.age_years - 25) / 65);
  const ages: [string, number][] = [['young', 1 - t], ['old', t]];
  const muscle = twoSided(clamp01(p.muscle), 'min', 'average', 'max');
  const weight = twoSided(clamp01(p.weight), 'min', 'average', 'max');
  const height = twoSided(clamp01(p.height), 'min', '', 'max');
  const cup = twoSided(clamp01(p.cup), 'min', '', 'max');
  for (const [gn, wg] of genders) {
    for (const [h, wh] of height) if (h) add(`height/${gn}-${h}`, wg * wh);
    for (const [an, wa] of ages) {
      add(`race/${gn}-${an}`, wg * wa);
      for (const [m, wm] of muscle) {
        for (const [w, ww] of weight) {
          const stem = `${gn}-${an}-${m}muscle-${w}weight`;
          if (!(m === 'average' && w === 'average')) add(`universal/${stem}`, wg * wa * wm * ww);
          if (gn === 'female') for (const [c, wc] of cup) if (c) add(`cup/${stem}-${c}cup`, wg * wa * wm * ww * wc);
        }
      }
    }
  }
  for (const [name, v] of Object.entries(p.local)) {
    const c = Math.max(-1, Math.min(1, v));
    if (c > 0) add(`local/${name}-incr`, c);
    else if (c < 0) add(`local/${name}-decr`, -c);
  }
  return out;
}

/** A made body: positions and joint ends, scaled and standing on y = 0. */
export interface BodyShape {
  positions: Float64Array;
  /** heads then tails, 3 per point. */
  joints: Float64Array;
}

/** Evaluates base + sum(weight x target), scales, and puts the soles on y = 0. */
export function evaluateBody(model: BodyModel, p: BodyParams, out?: BodyShape): BodyShape {
  const positions = out?.positions ?? new Float64Array(model.base.length);
  const joints = out?.joints ?? new Float64Array(model.baseJoints.length);
  positions.set(model.base);
  joints.set(model.baseJoints);
  for (const [name, w] of targetWeights(p)) {
    const t = model.targets.get(name);
    if (!t) continue;
    addTarget(positions, joints, t, w);
  }
  placeOnFloor({ positions, joints }, p.scale);
  return { positions, joints };
}

/** positions += w x target (its vertices and joints). */
export function addTarget(positions: Float64Array, joints: Float64Array, t: BodyTarget, w: number): void {
  const { indices, deltas } = t;
  for (let i = 0; i < indices.length; i++) {
    const v = 3 * indices[i];
    positions[v] += w * deltas[3 * i];
    positions[v + 1] += w * deltas[3 * i + 1];
    positions[v + 2] += w * deltas[3 * i + 2];
  }
  for (let i = 0; i < joints.length; i++) joints[i] += w * t.joints[i];
}

/** Scales about the origin and shifts vertically so that the lowest vertex is at y = 0. */
export function placeOnFloor(shape: BodyShape, scale: number): void {
  const { positions, joints } = shape;
  let minY = Infinity;
  for (let i = 1; i < positions.length; i += 3) if (positions[i] < minY) minY = positions[i];
  for (const a of [positions, joints]) {
    for (let i = 0; i < a.length; i += 3) {
      a[i] *= scale; a[i + 1] = (a[i + 1] - minY) * scale; a[i + 2] *= scale;
    }
  }
}
