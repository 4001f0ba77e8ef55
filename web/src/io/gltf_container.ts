// A glTF 2.0 file as it stores its data: the GLB container or .gltf JSON, its buffers (GLB
// chunk, data: URIs, external files the caller gives) and accessors read as doubles. Only the
// parts of the JSON document that garment-fit reads are typed here.
import { InputError, type FileInput } from './types';
import { MAX_VERTICES } from './mesh_check';


export interface GAccessor {
  bufferView?: number; byteOffset?: number; componentType: number; normalized?: boolean;
  count: number; type: string; min?: number[]; max?: number[];
  sparse?: { count: number; indices: { bufferView: number; byteOffset?: number; componentType: number }; values: { bufferView: number; byteOffset?: number } };
}
export interface GBufferView { buffer: number; byteOffset?: number; byteLength: number; byteStride?: number }
export interface GPrimitive { attributes: Record<string, number>; indices?: number; mode?: number; targets?: unknown[] }
export interface GMesh { name?: string; primitives: GPrimitive[]; extras?: { pieces?: unknown } }
export interface GNode {
  name?: string; children?: number[]; mesh?: number; skin?: number;
  matrix?: number[]; translation?: number[]; rotation?: number[]; scale?: number[];
}
export interface GSkin { joints: number[]; inverseBindMatrices?: number; skeleton?: number; name?: string }
export interface GDoc {
  asset?: { version?: string }; scene?: number; scenes?: { nodes?: number[] }[]; nodes?: GNode[];
  meshes?: GMesh[]; skins?: GSkin[]; accessors?: GAccessor[]; bufferViews?: GBufferView[];
  buffers?: { uri?: string; byteLength: number }[]; extensionsRequired?: string[];
}

const COMPONENT_SIZE: Record<number, number> = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
const TYPE_SIZE: Record<string, number> = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };
export const GLB_MAGIC = 0x46546c67; // "glTF"
export const CHUNK_JSON = 0x4e4f534a;
export const CHUNK_BIN = 0x004e4942;

const B64 = new Int16Array(128).fill(-1);
'ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/'.split('').forEach((ch, i) => { B64[ch.charCodeAt(0)] = i; });
B64['-'.charCodeAt(0)] = 62; B64['_'.charCodeAt(0)] = 63;

function decodeBase64(s: string, where: string): Uint8Array {
  const out = new Uint8Array(Math.floor((s.length * 3) / 4) + 3);
  let acc = 0, bits = 0, n = 0;
  for (let i = 0; i < s.length; i++) {
    const c = s.charCodeAt(i);
    if (c === 61) break; // '='
    if (c === 32 || c === 10 || c === 13 || c === 9) continue;
    const v = c < 128 ? B64[c] : -1;
    if (v < 0) throw new InputError(`${where}: bad base64 data`);
    acc = (acc << 6) | v;
    bits += 6;
    if (bits >= 8) { bits -= 8; out[n++] = (acc >> bits) & 0xff; }
  }
  return out.subarray(0, n);
}

/** The bytes start with the GLB magic, "glTF". */
export function looksLikeGlb(input: FileInput): boolean {
  if (typeof input === 'string') return false;
  const b = input instanceof Uint8Array ? input : new Uint8Array(input);
  return b.length >= 4 && b[0] === 0x67 && b[1] === 0x6c && b[2] === 0x54 && b[3] === 0x46; // "glTF"
}

/** Splits a .glb into its JSON and binary chunk, or reads .gltf JSON text. */
export function openContainer(input: FileInput, name: string): { doc: GDoc; bin?: Uint8Array } {
  let text: string;
  let bin: Uint8Array | undefined;
  if (typeof input === 'string') {
    text = input;
  } else {
    const bytes = input instanceof Uint8Array ? input : new Uint8Array(input);
    const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    if (bytes.length >= 4 && dv.getUint32(0, true) === GLB_MAGIC) {
      if (bytes.length < 20) throw new InputError(`${name}: truncated GLB file (${bytes.length} bytes)`);
      const version = dv.getUint32(4, true);
      if (version !== 2) throw new InputError(`${name}: GLB version ${version}; only glTF 2.0 is supported`);
      const total = Math.min(dv.getUint32(8, true), bytes.length);
      let off = 12;
      let json: Uint8Array | undefined;
      while (off + 8 <= total) {
        const len = dv.getUint32(off, true), type = dv.getUint32(off + 4, true);
        if (off + 8 + len > total) throw new InputError(`${name}: truncated GLB chunk at byte ${off}`);
        const chunk = bytes.subarray(off + 8, off + 8 + len);
        if (type === CHUNK_JSON && !json) json = chunk;
        else if (type === CHUNK_BIN && !bin) bin = chunk;
        off += 8 + len;
      }
      if (!json) throw new InputError(`${name}: GLB file without a JSON chunk`);
      text = new TextDecoder().decode(json);
    } else {
      text = new TextDecoder().decode(bytes);
    }
  }
  let doc: unknown;
  try {
    doc = JSON.parse(text.charCodeAt(0) === 0xfeff ? text.slice(1) : text);
  } catch (e) {
    throw new InputError(`${name} is neither a GLB file nor valid glTF JSON (${e instanceof Error ? e.message : String(e)})`);
  }
  if (typeof doc !== 'object' || doc === null || Array.isArray(doc)) throw new InputError(`${name}: the glTF JSON is not an object`);
  const d = doc as GDoc;
  const version = d.asset?.version;
  if (typeof version !== 'string' || !version.startsWith('2.')) {
    throw new InputError(`${name}: glTF version ${JSON.stringify(version)}; only glTF 2.0 is supported`);
  }
  return { doc: d, bin };
}

/**
 * The URIs of external buffers a .gltf refers to (not data: URIs, not the GLB chunk), for the
 * caller to read and pass to readGltf as `externalBuffers` (this module reads no files).
 */
export function gltfExternalUris(input: FileInput, name = 'glTF file'): string[] {
  const { doc } = openContainer(input, name);
  return (doc.buffers ?? []).map((b) => b.uri).filter((u): u is string => typeof u === 'string' && !u.startsWith('data:'));
}

/** Contents of external buffer files, keyed by the URI exactly as the .gltf writes it. */
export type ExternalBuffers = Record<string, Uint8Array>;

/** The buffers of a glTF file (GLB chunk, data: URIs, external files) and its accessors read from them, bounds-checked. */
export class GltfAccessors {
  private buffers: Uint8Array[];

  constructor(readonly doc: GDoc, readonly name: string, bin: Uint8Array | undefined, externalBuffers: ExternalBuffers = {}) {
    const list = doc.buffers ?? [];
    this.buffers = list.map((b, i) => {
      if (b.uri === undefined) {
        if (i === 0 && bin) return bin;
        throw new InputError(`${name}: buffer ${i} has no data (no uri and no GLB binary chunk)`);
      }
      if (b.uri.startsWith('data:')) {
        const comma = b.uri.indexOf(',');
        if (comma < 0 || !b.uri.slice(0, comma).endsWith(';base64')) throw new InputError(`${name}: buffer ${i} has a data: URI that is not base64`);
        return decodeBase64(b.uri.slice(comma + 1), `${name}: buffer ${i}`);
      }
      const ext = externalBuffers[b.uri] ?? externalBuffers[decodeURIComponent(b.uri)];
      if (!ext) throw new InputError(`${name}: buffer ${i} is in the external file '${b.uri}', which was not provided`);
      return ext;
    });
  }

  fail(what: string): never {
    throw new InputError(`${this.name}: ${what}`);
  }

  /** Bytes of a buffer view, bounds-checked. */
  private view(index: number): { bytes: Uint8Array; stride?: number } {
    const bv = this.doc.bufferViews?.[index];
    if (!bv) this.fail(`buffer view ${index} does not exist`);
    const buf = this.buffers[bv.buffer];
    if (!buf) this.fail(`buffer view ${index} refers to missing buffer ${bv.buffer}`);
    const off = bv.byteOffset ?? 0;
    if (off + bv.byteLength > buf.length) this.fail(`buffer view ${index} runs past the end of buffer ${bv.buffer}`);
    return { bytes: buf.subarray(off, off + bv.byteLength), stride: bv.byteStride };
  }

  private readComponents(bytes: Uint8Array, byteOffset: number, stride: number, count: number, ncomp: number,
    ctype: number, normalized: boolean, out: Float64Array, what: string): void {
    const csize = COMPONENT_SIZE[ctype];
    if (count > 0 && byteOffset + stride * (count - 1) + csize * ncomp > bytes.length) this.fail(`${what} runs past the end of its buffer view`);
    const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
    for (let i = 0; i < count; i++) {
      const base = byteOffset + i * stride;
      for (let k = 0; k < ncomp; k++) {
        const o = base + k * csize;
        let v: number;
        switch (ctype) {
          case 5126: v = dv.getFloat32(o, true); break;
          case 5125: v = dv.getUint32(o, true); break;
          case 5123: v = dv.getUint16(o, true); if (normalized) v /= 65535; break;
          case 5122: v = dv.getInt16(o, true); if (normalized) v = Math.max(v / 32767, -1); break;
          case 5121: v = dv.getUint8(o); if (normalized) v /= 255; break;
          default: v = dv.getInt8(o); if (normalized) v = Math.max(v / 127, -1); break;
        }
        out[i * ncomp + k] = v;
      }
    }
  }

  /** An accessor's elements as doubles (count x components), sparse substitution included. */
  accessor(index: number, what: string): { data: Float64Array; count: number; ncomp: number } {
    const acc = this.doc.accessors?.[index];
    if (!acc) this.fail(`${what}: accessor ${index} does not exist`);
    const ncomp = TYPE_SIZE[acc.type];
    const csize = COMPONENT_SIZE[acc.componentType];
    if (!ncomp || !csize) this.fail(`${what}: accessor ${index} has an unknown type ${acc.type}/${acc.componentType}`);
    if (!Number.isInteger(acc.count) || acc.count < 0) this.fail(`${what}: accessor ${index} has a bad count`);
    const normalized = acc.normalized === true;
    const source = acc.bufferView !== undefined ? this.view(acc.bufferView) : undefined;
    if (source) {
      // Bounds first, so that a corrupt count cannot make us allocate gigabytes.
      const stride = source.stride ?? csize * ncomp;
      if (acc.count > 0 && (acc.byteOffset ?? 0) + stride * (acc.count - 1) + csize * ncomp > source.bytes.length) {
        this.fail(`${what} (accessor ${index}) runs past the end of its buffer view`);
      }
    } else if (acc.count > 16 * MAX_VERTICES) {
      this.fail(`${what}: accessor ${index} has ${acc.count} elements`);
    }
    const data = new Float64Array(acc.count * ncomp);
    if (source) {
      const { bytes, stride } = source;
      this.readComponents(bytes, acc.byteOffset ?? 0, stride ?? csize * ncomp, acc.count, ncomp, acc.componentType, normalized, data, `${what} (accessor ${index})`);
    }
    const sp = acc.sparse;
    if (sp) {
      if (!Number.isInteger(sp.count) || sp.count < 1 || sp.count > acc.count) this.fail(`${what}: accessor ${index} has a bad sparse count`);
      const idx = new Float64Array(sp.count);
      const iv = this.view(sp.indices.bufferView);
      const isz = COMPONENT_SIZE[sp.indices.componentType];
      if (!isz) this.fail(`${what}: accessor ${index} has bad sparse index type`);
      this.readComponents(iv.bytes, sp.indices.byteOffset ?? 0, isz, sp.count, 1, sp.indices.componentType, false, idx, `${what} sparse indices`);
      const vals = new Float64Array(sp.count * ncomp);
      const vv = this.view(sp.values.bufferView);
      this.readComponents(vv.bytes, sp.values.byteOffset ?? 0, csize * ncomp, sp.count, ncomp, acc.componentType, normalized, vals, `${what} sparse values`);
      for (let i = 0; i < sp.count; i++) {
        const e = idx[i];
        if (e >= acc.count) this.fail(`${what}: accessor ${index} has a sparse index out of range`);
        for (let k = 0; k < ncomp; k++) data[e * ncomp + k] = vals[i * ncomp + k];
      }
    }
    return { data, count: acc.count, ncomp };
  }
}

/**
 * The triangles of a primitive's index list in glTF mode `mode` (4 list, 5 strip, 6 fan), each
 * index offset by `base`: strips alternate winding, fans pivot on the first index.
 */
export function triangleList(idx: ArrayLike<number>, mode: number, base: number): Uint32Array {
  if (mode === 4) {
    const m = 3 * Math.floor(idx.length / 3);
    const tris = new Uint32Array(m);
    for (let i = 0; i < m; i++) tris[i] = base + idx[i];
    return tris;
  }
  const m = Math.max(idx.length - 2, 0);
  const tris = new Uint32Array(3 * m);
  for (let t = 0; t < m; t++) {
    const a = mode === 5 ? idx[t + (t & 1)] : idx[0];
    const b = mode === 5 ? idx[t + 1 - (t & 1)] : idx[t + 1];
    tris[3 * t] = base + a; tris[3 * t + 1] = base + b; tris[3 * t + 2] = base + idx[t + 2];
  }
  return tris;
}
