// The project file: the whole work (body, garment, skeleton edits, regions, girths) as one
// JSON document, typed arrays as little-endian base64. Autosave stores the same object with
// the arrays as they are (IndexedDB clones typed arrays natively).
import type { EmbeddedSkeleton } from '../core/core';
import type { BodySkin, NodeTRS } from '../io/gltf';
import { InputError, type MeshData, type SkeletonData } from '../io/types';
import type { Girth, Work } from '../editor/work';

export const PROJECT_FORMAT = 'garment-fit-project';
export const PROJECT_VERSION = 1;

/** The work with arrays kept as typed arrays (autosave) or base64 strings (file). */
interface Snapshot<A> {
  format: typeof PROJECT_FORMAT;
  version: number;
  body: {
    name: string; demoId?: string; mesh: MeshOf<A>; skeleton: { names: string[]; parents: A; heads: A; tails: A; rotations?: A };
    /** A skinned glTF body's rig (joints as the skeleton's), to rig a GLB export. */
    skin?: { joints: A; weights: A; local: NodeTRS[]; rootFrame: number[]; rootFrameName?: string };
  };
  garment: { name: string; demo?: boolean; objText?: string; mesh: MeshOf<A> };
  garmentSkeleton: { heads: A; tails: A; constrained: A } | null;
  regions: A | null;
  girths: { id: number; point: number[]; normal: number[]; tilt_deg: [number, number]; target: A | null }[];
  /** The fit was draped and the drape kept (Work.draped). */
  draped?: boolean;
}
interface MeshOf<A> {
  positions: A;
  indices: A;
  pieces?: MeshData['pieces'];
}

type Arr = Float64Array | Uint32Array | Int32Array | Uint8Array;
export type WorkSnapshot = Snapshot<Arr>;

/** What a project restores: inputs and edits, plus the garment's original OBJ text. */
export type LoadedWork = Work & { body: NonNullable<Work['body']>; garment: NonNullable<Work['garment']> };

export function snapshot(w: Work): WorkSnapshot | null {
  if (!w.body || !w.garment) return null;
  return {
    format: PROJECT_FORMAT,
    version: PROJECT_VERSION,
    body: {
      name: w.body.name,
      demoId: w.body.demoId,
      mesh: { positions: w.body.mesh.positions, indices: w.body.mesh.indices },
      skeleton: { names: w.body.skeleton.names, parents: w.body.skeleton.parents, heads: w.body.skeleton.heads, tails: w.body.skeleton.tails, rotations: w.body.skeleton.rotations },
      ...(w.body.skin && { skin: {
        joints: Uint32Array.from(w.body.skin.weights.joints), weights: Float64Array.from(w.body.skin.weights.weights),
        local: w.body.skin.rig.local, rootFrame: w.body.skin.rig.rootFrame, rootFrameName: w.body.skin.rig.rootFrameName,
      } }),
    },
    garment: {
      name: w.garment.name,
      demo: w.garment.demo,
      objText: w.garment.objText,
      mesh: { positions: w.garment.mesh.positions, indices: w.garment.mesh.indices, pieces: w.garment.mesh.pieces },
    },
    garmentSkeleton: w.garmentSkeleton ? { heads: w.garmentSkeleton.heads, tails: w.garmentSkeleton.tails, constrained: w.garmentSkeleton.constrained } : null,
    regions: w.regions,
    girths: w.girths.map((g) => ({ id: g.id, point: [...g.plane.point], normal: [...g.plane.normal], tilt_deg: g.tilt_deg, target: g.target })),
    ...(w.draped && { draped: true }),
  };
}

/** A snapshot (from autosave) back into work; throws InputError when it does not hold together. */
export function restore(s: WorkSnapshot, what = 'the saved work'): LoadedWork {
  if (s?.format !== PROJECT_FORMAT) throw new InputError(`${what} is not a garment-fit project`);
  if (s.version > PROJECT_VERSION) throw new InputError(`${what} is from a newer version (${s.version}) of this app`);
  const f64 = (a: unknown, n: number | null, name: string) => typed(a, Float64Array, n, `${what}: ${name}`);
  const bodyMesh: MeshData = { positions: f64(s.body?.mesh?.positions, null, 'body positions'), indices: typed(s.body?.mesh?.indices, Uint32Array, null, `${what}: body faces`) };
  const nb = bodyMesh.positions.length / 3;
  const sk = s.body.skeleton;
  const nj = sk?.names?.length ?? 0;
  const skeleton: SkeletonData = {
    names: sk.names,
    parents: typed(sk.parents, Int32Array, nj, `${what}: skeleton parents`),
    heads: f64(sk.heads, 3 * nj, 'skeleton heads'),
    tails: f64(sk.tails, 3 * nj, 'skeleton tails'),
  };
  if (sk.rotations) skeleton.rotations = f64(sk.rotations, 4 * nj, 'skeleton rotations');
  const garmentMesh: MeshData = {
    positions: f64(s.garment?.mesh?.positions, null, 'garment positions'),
    indices: typed(s.garment?.mesh?.indices, Uint32Array, null, `${what}: garment faces`),
    pieces: s.garment.mesh.pieces,
  };
  const gs = s.garmentSkeleton;
  const garmentSkeleton: EmbeddedSkeleton | null = gs
    ? { heads: f64(gs.heads, 3 * nj, 'garment skeleton'), tails: f64(gs.tails, 3 * nj, 'garment skeleton'), constrained: typed(gs.constrained, Uint8Array, nj, `${what}: garment skeleton`) }
    : null;
  const girths: Girth[] = (s.girths ?? []).map((g, i) => ({
    id: Number(g.id) || i + 1,
    plane: { point: vec3(g.point, `${what}: girth ${i + 1} point`), normal: vec3(g.normal, `${what}: girth ${i + 1} normal`) },
    tilt_deg: [Number(g.tilt_deg?.[0]) || 0, Number(g.tilt_deg?.[1]) || 0],
    target: g.target ? f64(g.target, 48, `girth ${i + 1} target`) : null,
  }));
  const skin = s.body.skin ? restoreSkin(s.body.skin, skeleton, nb, what) : undefined;
  return {
    body: { name: String(s.body.name ?? 'body'), mesh: bodyMesh, skeleton, demoId: s.body.demoId, ...(skin && { skin }) },
    garment: { name: String(s.garment.name ?? 'garment'), mesh: garmentMesh, demo: !!s.garment.demo, objText: s.garment.objText },
    garmentSkeleton,
    regions: s.regions ? f64(s.regions, nb, 'regions') : null,
    girths,
    draped: s.draped === true,
  };
}

function restoreSkin(s: NonNullable<WorkSnapshot['body']['skin']>, skeleton: SkeletonData, nb: number, what: string): BodySkin {
  const nj = skeleton.names.length;
  const numbers = (a: unknown, n: number) => Array.isArray(a) && a.length === n && a.every(Number.isFinite);
  if (!Array.isArray(s.local) || s.local.length !== nj || !s.local.every((l) => numbers(l?.translation, 3) && numbers(l?.rotation, 4) && numbers(l?.scale, 3)) || !numbers(s.rootFrame, 16)) {
    throw new InputError(`${what}: the body's rig does not match its ${nj} joints`);
  }
  const joints = typed(s.joints, Uint32Array, 4 * nb, `${what}: skin joints`);
  if (joints.some((j) => j >= nj)) throw new InputError(`${what}: the body's skin names joints its skeleton does not have`);
  return {
    rig: { names: skeleton.names, parents: skeleton.parents, local: s.local, rootFrame: s.rootFrame, ...(s.rootFrameName !== undefined && { rootFrameName: String(s.rootFrameName) }) },
    weights: { joints: Uint16Array.from(joints), weights: Float32Array.from(typed(s.weights, Float64Array, 4 * nb, `${what}: skin weights`)) },
  };
}

/** The project file's text. */
export function projectJson(w: Work): string {
  const s = snapshot(w);
  if (!s) throw new InputError('there is nothing to save yet: load a body and a garment first');
  return JSON.stringify(s, (_k, v) => (ArrayBuffer.isView(v) ? { $b64: kindOf(v as Arr), data: toBase64(v as Arr) } : v));
}

export function parseProject(text: string, what: string): LoadedWork {
  let json: unknown;
  try {
    json = JSON.parse(text, (_k, v) => (v && typeof v === 'object' && typeof v.$b64 === 'string' ? fromBase64(v.$b64, v.data, what) : v));
  } catch (e) {
    if (e instanceof InputError) throw e;
    throw new InputError(`${what} is not valid JSON (${(e as Error).message})`);
  }
  return restore(json as WorkSnapshot, what);
}

/** True when a JSON text looks like a project file (and not a skeleton or regions file). */
export function looksLikeProject(text: string): boolean {
  return text.slice(0, 200).includes(`"format":"${PROJECT_FORMAT}"`);
}

const KINDS = { f64: Float64Array, u32: Uint32Array, i32: Int32Array, u8: Uint8Array } as const;
type Kind = keyof typeof KINDS;

function kindOf(a: Arr): Kind {
  if (a instanceof Float64Array) return 'f64';
  if (a instanceof Uint32Array) return 'u32';
  if (a instanceof Int32Array) return 'i32';
  return 'u8';
}

function toBase64(a: Arr): string {
  const bytes = new Uint8Array(a.buffer, a.byteOffset, a.byteLength);
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

function fromBase64(kind: string, data: unknown, what: string): Arr {
  const C = KINDS[kind as Kind];
  if (!C || typeof data !== 'string') throw new InputError(`${what} has an array of unknown kind '${kind}'`);
  let s: string;
  try {
    s = atob(data);
  } catch {
    throw new InputError(`${what} has an array that is not valid base64`);
  }
  const bytes = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) bytes[i] = s.charCodeAt(i);
  if (bytes.length % C.BYTES_PER_ELEMENT) throw new InputError(`${what} has a truncated array`);
  return new C(bytes.buffer);
}

function typed<C extends typeof Float64Array | typeof Uint32Array | typeof Int32Array | typeof Uint8Array>(
  a: unknown, C: C, n: number | null, what: string,
): InstanceType<C> {
  let out: Arr;
  if (a instanceof C) out = a as Arr;
  else if (ArrayBuffer.isView(a) || Array.isArray(a)) out = C.from(a as ArrayLike<number>);
  else throw new InputError(`${what} is missing`);
  if (n !== null && out.length !== n) throw new InputError(`${what} has ${out.length} values, expected ${n}`);
  return out as InstanceType<C>;
}

function vec3(v: unknown, what: string): [number, number, number] {
  if (!Array.isArray(v) || v.length !== 3 || !v.every((x) => Number.isFinite(x))) throw new InputError(`${what} is not 3 numbers`);
  return [v[0], v[1], v[2]];
}
