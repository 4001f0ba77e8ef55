// glTF 2.0 reading (.glb, .gltf with data: or caller-supplied buffers) and GLB writing.
// Hand-written to stay small in the browser bundle. A skinned body comes out in its pose
// (linear blend skinning as three.js shows it) with the skin's joints as its skeleton.
import { InputError, type FileInput, type MeshData, type MeshPiece, type SkeletonData } from './types';
import { fillTails } from './skeleton';
import { MAX_VERTICES, countDegenerateTriangles } from './mesh_check';
import { decompose, fromTRS, identity, invertAffine, isIdentity, multiply, rotationOf, type Mat4, type NodeTRS } from './mat4';
import { vertexNormals } from './normals';
import { coincidentVertices, mergeVertices } from './weld_coincident';

export { vertexNormals };
export type { NodeTRS };

// ---------------------------------------------------------------------------------------------
// The JSON document (only the parts read here).

interface GAccessor {
  bufferView?: number; byteOffset?: number; componentType: number; normalized?: boolean;
  count: number; type: string; min?: number[]; max?: number[];
  sparse?: { count: number; indices: { bufferView: number; byteOffset?: number; componentType: number }; values: { bufferView: number; byteOffset?: number } };
}
interface GBufferView { buffer: number; byteOffset?: number; byteLength: number; byteStride?: number }
interface GPrimitive { attributes: Record<string, number>; indices?: number; mode?: number; targets?: unknown[] }
interface GMesh { name?: string; primitives: GPrimitive[]; extras?: { pieces?: unknown } }
interface GNode {
  name?: string; children?: number[]; mesh?: number; skin?: number;
  matrix?: number[]; translation?: number[]; rotation?: number[]; scale?: number[];
}
interface GSkin { joints: number[]; inverseBindMatrices?: number; skeleton?: number; name?: string }
interface GDoc {
  asset?: { version?: string }; scene?: number; scenes?: { nodes?: number[] }[]; nodes?: GNode[];
  meshes?: GMesh[]; skins?: GSkin[]; accessors?: GAccessor[]; bufferViews?: GBufferView[];
  buffers?: { uri?: string; byteLength: number }[]; extensionsRequired?: string[];
}

const COMPONENT_SIZE: Record<number, number> = { 5120: 1, 5121: 1, 5122: 2, 5123: 2, 5125: 4, 5126: 4 };
const TYPE_SIZE: Record<string, number> = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4, MAT2: 4, MAT3: 9, MAT4: 16 };
const GLB_MAGIC = 0x46546c67; // "glTF"
const CHUNK_JSON = 0x4e4f534a;
const CHUNK_BIN = 0x004e4942;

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

/** Splits a .glb into its JSON and binary chunk, or reads .gltf JSON text. */
function openContainer(input: FileInput, name: string): { doc: GDoc; bin?: Uint8Array } {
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

export interface ReadGltfOptions {
  /** Contents of external buffer files, keyed by the URI exactly as the .gltf writes it. */
  externalBuffers?: Record<string, Uint8Array>;
}

export interface GltfReadResult {
  /** The mesh in its displayed state: posed by its skin, or placed by its node's transform. */
  mesh: MeshData;
  /** The skin's joints, posed, when the mesh is skinned. */
  skeleton?: SkeletonData;
  /** The skin's joint nodes and weights, when every vertex has some: to rig what is fitted onto it. */
  skin?: BodySkin;
  /** The skinned mesh and its skeleton in the bind pose (the pose it was modelled in). */
  bindPose?: BindPose;
  meshName: string;
  /** One line each: what was chosen or ignored, for the user. */
  notes: string[];
}

/** A rigged body's skin: its joint nodes as the file has them, and 4 weights per vertex (joints
 *  index the skeleton read with it). */
export interface BodySkin {
  rig: GltfRig;
  weights: { joints: Uint16Array; weights: Float32Array };
}

/** A rigged body in its bind pose: vertex positions and the skeleton's joints and tails. */
export interface BindPose {
  positions: Float64Array;
  heads: Float64Array;
  tails: Float64Array;
}


/**
 * The joints of a skin as nodes, per skeleton joint (SkeletonData order): names, local
 * transforms relative to the parent joint (a root's relative to `rootFrame`), in the pose the
 * file shows. Written out again with a mesh fitted in that pose, they make its skin: an
 * animation of the body's joints (by name) then moves it as it moves the body.
 */
export interface GltfRig {
  names: string[];
  parents: Int32Array;
  local: NodeTRS[];
  /** World matrix (column-major) of the node the root joints hang from; identity when none. */
  rootFrame: number[];
  rootFrameName?: string;
}

class GltfReader {
  private buffers: Uint8Array[];

  constructor(readonly doc: GDoc, readonly name: string, bin: Uint8Array | undefined, options: ReadGltfOptions) {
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
      const ext = options.externalBuffers?.[b.uri] ?? options.externalBuffers?.[decodeURIComponent(b.uri)];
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

/** World matrices of all nodes (node TRS as stored), with the parent of each node. */
function nodeTransforms(doc: GDoc, fail: (w: string) => never): { world: Mat4[]; parent: Int32Array } {
  const nodes = doc.nodes ?? [];
  const n = nodes.length;
  const parent = new Int32Array(n).fill(-1);
  nodes.forEach((node, i) => {
    for (const c of node.children ?? []) {
      if (!Number.isInteger(c) || c < 0 || c >= n) fail(`node ${i} has a child ${c} that does not exist`);
      if (parent[c] !== -1 || c === i) fail(`node ${c} has more than one parent`);
      parent[c] = i;
    }
  });
  const local = nodes.map((node, i) => {
    if (node.matrix) {
      if (node.matrix.length !== 16 || !node.matrix.every(Number.isFinite)) fail(`node ${i} has a bad matrix`);
      return Float64Array.from(node.matrix);
    }
    const m = fromTRS(node.translation, node.rotation, node.scale);
    if (!m.every(Number.isFinite)) fail(`node ${i} has a non-finite transform`);
    return m;
  });
  const world: (Mat4 | undefined)[] = new Array(n);
  const compute = (i: number): Mat4 => {
    // Iterative walk up to the root (a cycle shows as a chain longer than the node count).
    const chain: number[] = [];
    let j = i;
    while (j >= 0 && !world[j]) {
      chain.push(j);
      if (chain.length > n) fail('the node hierarchy has a cycle');
      j = parent[j];
    }
    let m = j >= 0 ? world[j]! : identity();
    for (let k = chain.length - 1; k >= 0; k--) {
      m = multiply(m, local[chain[k]]);
      world[chain[k]] = m;
    }
    return world[i]!;
  };
  for (let i = 0; i < n; i++) compute(i);
  return { world: world as Mat4[], parent };
}

/** Node indices in scene order (depth first), then nodes of no scene. */
function nodeOrder(doc: GDoc, parent: Int32Array): number[] {
  const nodes = doc.nodes ?? [];
  const seen = new Uint8Array(nodes.length);
  const order: number[] = [];
  const scenes = doc.scenes ?? [];
  const sceneIdx = doc.scene ?? 0;
  const visit = (root: number) => {
    const stack = [root];
    while (stack.length) {
      const i = stack.pop()!;
      if (i < 0 || i >= nodes.length || seen[i]) continue;
      seen[i] = 1;
      order.push(i);
      const ch = nodes[i].children ?? [];
      for (let k = ch.length - 1; k >= 0; k--) stack.push(ch[k]);
    }
  };
  for (const r of scenes[sceneIdx]?.nodes ?? []) visit(r);
  for (let i = 0; i < nodes.length; i++) if (parent[i] === -1) visit(i);
  for (let i = 0; i < nodes.length; i++) visit(i);
  return order;
}

const UNSUPPORTED_REQUIRED: Record<string, string> = {
  KHR_draco_mesh_compression: 'Draco mesh compression',
  EXT_meshopt_compression: 'meshopt compression',
  KHR_meshopt_compression: 'meshopt compression',
};

/**
 * Reads the first skinned mesh of a glTF 2.0 file (or the first mesh), all its triangle
 * primitives. Skinned: posed by linear blend skinning, v' = sum_k w_k * J_k * IBM_k * v with J_k
 * the joint's world matrix (node TRS as stored; glTF ignores the mesh node's own transform), and
 * its skeleton from the skin (heads = posed joint positions). Not skinned: placed by its node's
 * world transform.
 */
export function readGltf(input: FileInput, name: string, options: ReadGltfOptions = {}): GltfReadResult {
  try {
    return readGltfUnchecked(input, name, options);
  } catch (e) {
    if (e instanceof InputError) throw e;
    // A structure this reader did not expect (a field of the wrong type, say): still bad input.
    throw new InputError(`${name}: malformed glTF (${e instanceof Error ? e.message : String(e)})`);
  }
}

function readGltfUnchecked(input: FileInput, name: string, options: ReadGltfOptions): GltfReadResult {
  const { doc, bin } = openContainer(input, name);
  for (const ext of doc.extensionsRequired ?? []) {
    if (UNSUPPORTED_REQUIRED[ext]) throw new InputError(`${name} uses ${UNSUPPORTED_REQUIRED[ext]} (${ext}), which is not supported; export it uncompressed`);
  }
  const rd = new GltfReader(doc, name, bin, options);
  const fail = (w: string): never => rd.fail(w);
  const meshes = doc.meshes ?? [];
  if (meshes.length === 0) fail('the file has no mesh');
  const nodes = doc.nodes ?? [];
  const { world, parent } = nodeTransforms(doc, fail);
  const order = nodeOrder(doc, parent);
  const notes: string[] = [];

  let nodeIdx = order.find((i) => nodes[i].mesh !== undefined && nodes[i].skin !== undefined);
  if (nodeIdx === undefined) nodeIdx = order.find((i) => nodes[i].mesh !== undefined);
  const meshIdx = nodeIdx !== undefined ? nodes[nodeIdx].mesh! : 0;
  const gmesh = meshes[meshIdx];
  if (!gmesh || !Array.isArray(gmesh.primitives)) fail(`mesh ${meshIdx} does not exist or has no primitives`);
  const meshName = gmesh.name || (nodeIdx !== undefined ? nodes[nodeIdx].name : undefined) || `mesh ${meshIdx}`;
  const meshNodes = order.filter((i) => nodes[i].mesh !== undefined);
  if (meshNodes.length > 1 || meshes.length > 1) {
    notes.push(`${name}: ${Math.max(meshNodes.length, meshes.length)} meshes; reading only '${meshName}'`);
  }
  const skinIdx = nodeIdx !== undefined ? nodes[nodeIdx].skin : undefined;
  const skin = skinIdx !== undefined ? doc.skins?.[skinIdx] : undefined;
  if (skinIdx !== undefined && !skin) fail(`skin ${skinIdx} does not exist`);

  // Skinning matrices J_k * IBM_k.
  let skinMats: Mat4[] | undefined;
  let bindHeads: Float64Array | undefined; // joint positions in the bind pose (from the IBMs)
  if (skin) {
    if (!Array.isArray(skin.joints) || skin.joints.length === 0) fail(`skin ${skinIdx} has no joints`);
    for (const j of skin.joints) if (!Number.isInteger(j) || j < 0 || j >= nodes.length) fail(`skin ${skinIdx} has a joint ${j} that is not a node`);
    let ibm: Float64Array | undefined;
    if (skin.inverseBindMatrices !== undefined) {
      const a = rd.accessor(skin.inverseBindMatrices, 'inverse bind matrices');
      if (a.ncomp !== 16 || a.count < skin.joints.length) fail(`skin ${skinIdx}: the inverse bind matrices are not ${skin.joints.length} MAT4`);
      ibm = a.data;
    }
    skinMats = skin.joints.map((j, k) => (ibm ? multiply(world[j], ibm.subarray(16 * k, 16 * k + 16)) : world[j]));
    if (ibm) {
      bindHeads = new Float64Array(3 * skin.joints.length);
      for (let k = 0; k < skin.joints.length && bindHeads; k++) {
        const inv = invertAffine(ibm.subarray(16 * k, 16 * k + 16));
        if (inv) bindHeads.set([inv[12], inv[13], inv[14]], 3 * k);
        else bindHeads = undefined;
      }
    }
  }
  const meshWorld = nodeIdx !== undefined ? world[nodeIdx] : identity();

  // Vertices: primitives sharing the same attribute accessors share vertices.
  const vertexSets = new Map<string, number>();
  const posChunks: Float64Array[] = [];
  const bindChunks: Float64Array[] = [];
  const weightChunks: { j: Uint16Array; w: Float32Array }[] = [];
  const triChunks: Uint32Array[] = [];
  const primPieces: { name: string; count: number }[] = [];
  let nv = 0;
  let unweighted = 0, rigidPrims = 0, morphs = 0, skipped = 0;
  gmesh.primitives.forEach((prim, pi) => {
    const what = `mesh '${meshName}' primitive ${pi}`;
    const mode = prim.mode ?? 4;
    if (mode < 4 || mode > 6) { skipped++; return; }
    const posAcc = prim.attributes?.POSITION;
    if (posAcc === undefined) fail(`${what} has no POSITION`);
    if (prim.targets && prim.targets.length) morphs++;
    const jointSets: number[] = [];
    for (let s = 0; prim.attributes[`JOINTS_${s}`] !== undefined && prim.attributes[`WEIGHTS_${s}`] !== undefined; s++) jointSets.push(s);
    const key = JSON.stringify([posAcc, ...jointSets.map((s) => [prim.attributes[`JOINTS_${s}`], prim.attributes[`WEIGHTS_${s}`]])]);
    let base = vertexSets.get(key);
    const count = doc.accessors?.[posAcc]?.count;
    if (typeof count === 'number' && nv + count > MAX_VERTICES && base === undefined) {
      fail(`mesh '${meshName}' has more than ${MAX_VERTICES} vertices (the limit)`);
    }
    const pos = rd.accessor(posAcc, `${what} POSITION`);
    if (pos.ncomp !== 3) fail(`${what}: POSITION is not VEC3`);
    if (base === undefined) {
      base = nv;
      vertexSets.set(key, base);
      const out = new Float64Array(3 * pos.count);
      if (skinMats && jointSets.length > 0) {
        const sets = jointSets.map((s) => ({
          j: rd.accessor(prim.attributes[`JOINTS_${s}`], `${what} JOINTS_${s}`),
          w: rd.accessor(prim.attributes[`WEIGHTS_${s}`], `${what} WEIGHTS_${s}`),
        }));
        for (const st of sets) {
          if (st.j.ncomp !== 4 || st.w.ncomp !== 4 || st.j.count < pos.count || st.w.count < pos.count) fail(`${what}: JOINTS/WEIGHTS must be VEC4 with one per vertex`);
        }
        const nj = skinMats.length;
        const top = { j: new Uint16Array(4 * pos.count), w: new Float32Array(4 * pos.count) };
        for (let v = 0; v < pos.count; v++) {
          const x = pos.data[3 * v], y = pos.data[3 * v + 1], z = pos.data[3 * v + 2];
          let ox = 0, oy = 0, oz = 0, wsum = 0;
          for (const st of sets) {
            for (let k = 0; k < 4; k++) {
              const w = st.w.data[4 * v + k];
              if (w === 0) continue;
              const ji = st.j.data[4 * v + k];
              if (ji >= nj) fail(`${what}: vertex ${v} uses joint ${ji}, but the skin has ${nj}`);
              // The four largest weights of all sets, for a rig of what is fitted onto the body.
              let slot = -1;
              for (let q = 0; q < 4; q++) if (top.w[4 * v + q] < w && (slot < 0 || top.w[4 * v + q] < top.w[4 * v + slot])) slot = q;
              if (slot >= 0) { top.w[4 * v + slot] = w; top.j[4 * v + slot] = ji; }
              const m = skinMats[ji];
              ox += w * (m[0] * x + m[4] * y + m[8] * z + m[12]);
              oy += w * (m[1] * x + m[5] * y + m[9] * z + m[13]);
              oz += w * (m[2] * x + m[6] * y + m[10] * z + m[14]);
              wsum += w;
            }
          }
          if (wsum > 0) {
            // Weights should sum to 1; renormalize small drifts (three.js normalizes too).
            out[3 * v] = ox / wsum; out[3 * v + 1] = oy / wsum; out[3 * v + 2] = oz / wsum;
          } else {
            unweighted++;
            out[3 * v] = x; out[3 * v + 1] = y; out[3 * v + 2] = z;
          }
        }
        weightChunks.push(top);
        bindChunks.push(pos.data.subarray(0, 3 * pos.count));
      } else {
        if (skinMats) rigidPrims++;
        const m = skinMats ? identity() : meshWorld;
        if (isIdentity(m)) out.set(pos.data);
        else for (let v = 0; v < pos.count; v++) {
          const x = pos.data[3 * v], y = pos.data[3 * v + 1], z = pos.data[3 * v + 2];
          out[3 * v] = m[0] * x + m[4] * y + m[8] * z + m[12];
          out[3 * v + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
          out[3 * v + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
        }
      }
      posChunks.push(out);
      nv += pos.count;
    }
    // Triangles.
    let idx: Float64Array;
    if (prim.indices !== undefined) {
      const a = rd.accessor(prim.indices, `${what} indices`);
      const ctype = doc.accessors![prim.indices].componentType;
      if (a.ncomp !== 1 || !(ctype === 5121 || ctype === 5123 || ctype === 5125)) fail(`${what}: indices must be unsigned integer scalars`);
      idx = a.data;
    } else {
      idx = new Float64Array(pos.count);
      for (let i = 0; i < pos.count; i++) idx[i] = i;
    }
    for (let i = 0; i < idx.length; i++) if (idx[i] >= pos.count) fail(`${what}: index ${idx[i]} is out of range (${pos.count} vertices)`);
    let tris: Uint32Array;
    if (mode === 4) {
      const m = Math.floor(idx.length / 3);
      tris = new Uint32Array(3 * m);
      for (let i = 0; i < 3 * m; i++) tris[i] = base + idx[i];
    } else {
      const m = Math.max(idx.length - 2, 0);
      tris = new Uint32Array(3 * m);
      for (let t = 0; t < m; t++) {
        // Strips alternate winding; fans pivot on the first index.
        const a = mode === 5 ? idx[t + (t & 1)] : idx[0];
        const b = mode === 5 ? idx[t + 1 - (t & 1)] : idx[t + 1];
        tris[3 * t] = base + a; tris[3 * t + 1] = base + b; tris[3 * t + 2] = base + idx[t + 2];
      }
    }
    triChunks.push(tris);
    primPieces.push({ name: `${meshName} ${pi}`, count: tris.length / 3 });
  });
  if (skipped) notes.push(`${name}: ${skipped} point or line primitives ignored`);
  if (morphs) notes.push(`${name}: morph targets ignored (the mesh is read without them)`);
  if (rigidPrims) notes.push(`${name}: ${rigidPrims} primitives of the skinned mesh have no JOINTS_0/WEIGHTS_0; taken unposed`);
  if (unweighted) notes.push(`${name}: ${unweighted} vertices have zero skin weights; kept in the bind pose`);

  const positions = new Float64Array(3 * nv);
  let o = 0;
  for (const c of posChunks) { positions.set(c, o); o += c.length; }
  const ntri = triChunks.reduce((s, c) => s + c.length, 0);
  const indices = new Uint32Array(ntri);
  o = 0;
  for (const c of triChunks) { indices.set(c, o); o += c.length; }
  if (nv === 0) fail(`mesh '${meshName}' has no vertices`);
  if (ntri === 0) fail(`mesh '${meshName}' has no triangles`);
  for (let i = 0; i < positions.length; i++) {
    if (!Number.isFinite(positions[i])) fail(`mesh '${meshName}': vertex ${Math.floor(i / 3)} has a non-finite coordinate`);
  }
  if (countDegenerateTriangles(positions, indices) === ntri / 3) fail(`mesh '${meshName}': all ${ntri / 3} triangles have zero area`);
  const mesh: MeshData = { positions, indices };
  const pieces = piecesFromExtras(gmesh.extras?.pieces, ntri / 3);
  if (pieces) mesh.pieces = pieces;
  else if (primPieces.length >= 2) {
    let first = 0;
    mesh.pieces = primPieces.map((p) => { const r = { name: p.name, firstTriangle: first, triangleCount: p.count }; first += p.count; return r; });
  }

  const result: GltfReadResult = { mesh, meshName, notes };
  if (skin && skinMats) {
    const { skeleton, slotOf, bind } = skinSkeleton(skin, nodes, parent, world, skinMats, bindHeads, notes, name);
    result.skeleton = skeleton;
    if (bind && bindChunks.length === posChunks.length) {
      const positions = new Float64Array(3 * nv);
      o = 0;
      for (const c of bindChunks) { positions.set(c, o); o += c.length; }
      result.bindPose = { positions, ...bind };
    }
    if (weightChunks.length === posChunks.length && !unweighted) {
      const joints = new Uint16Array(4 * nv), weights = new Float32Array(4 * nv);
      o = 0;
      for (const c of weightChunks) {
        for (let i = 0; i < c.j.length; i++) joints[o + i] = c.w[i] > 0 ? slotOf[c.j[i]] : 0;
        weights.set(c.w, o);
        o += c.j.length;
      }
      result.skin = { rig: skinRig(skin, skeleton, slotOf, nodes, parent, world), weights: { joints, weights } };
    }
  }
  return weldSeams(result, name);
}

// Vertices split at UV seams are one vertex of the body: merged where they coincide in the
// bind pose (or as placed, for an unskinned mesh) and in their skin weights.
function weldSeams(r: GltfReadResult, name: string): GltfReadResult {
  const to = coincidentVertices(r.bindPose?.positions ?? r.mesh.positions);
  if (!to) return r;
  const w = r.skin?.weights;
  if (w) {
    for (let i = 0; i < to.length; i++) {
      if (to[i] === i) continue;
      for (let k = 0; k < 4; k++) if (w.weights[4 * i + k] !== w.weights[4 * to[i] + k] || w.joints[4 * i + k] !== w.joints[4 * to[i] + k]) { to[i] = i; break; }
    }
  }
  const per: { data: ArrayLike<number>; stride: number }[] = [{ data: r.mesh.positions, stride: 3 }];
  if (r.bindPose) per.push({ data: r.bindPose.positions, stride: 3 });
  if (w) per.push({ data: w.joints, stride: 4 }, { data: w.weights, stride: 4 });
  const merged = mergeVertices(r.mesh, to, per);
  const removed = to.length - merged.mesh.positions.length / 3;
  if (!removed) return r;
  const out: GltfReadResult = { ...r, mesh: { ...merged.mesh, positions: merged.perVertex[0] }, notes: [...r.notes, `${name}: ${removed} vertices split at seams (UVs, normals) welded, ${merged.mesh.positions.length / 3} left`] };
  let next = 1;
  if (r.bindPose) out.bindPose = { ...r.bindPose, positions: merged.perVertex[next++] };
  if (r.skin && w) out.skin = { rig: r.skin.rig, weights: { joints: Uint16Array.from(merged.perVertex[next]), weights: Float32Array.from(merged.perVertex[next + 1]) } };
  return out;
}

function piecesFromExtras(v: unknown, ntri: number): MeshPiece[] | undefined {
  if (!Array.isArray(v) || v.length === 0) return undefined;
  let next = 0;
  for (const p of v) {
    if (typeof p !== 'object' || p === null) return undefined;
    const q = p as Record<string, unknown>;
    if (typeof q.name !== 'string' || q.firstTriangle !== next || typeof q.triangleCount !== 'number' || !Number.isInteger(q.triangleCount) || q.triangleCount < 0) return undefined;
    next += q.triangleCount;
  }
  if (next !== ntri) return undefined;
  return v.map((p: MeshPiece) => ({ name: p.name, firstTriangle: p.firstTriangle, triangleCount: p.triangleCount }));
}

/**
 * The skin's joints as a skeleton: parents = nearest joint ancestor, in a parents-first order;
 * heads = posed joint positions; rotations = rotation part of each skinning matrix (bind -> pose).
 */
function skinSkeleton(skin: GSkin, nodes: GNode[], parent: Int32Array, world: Mat4[], skinMats: Mat4[],
  bindHeads: Float64Array | undefined, notes: string[], name: string): { skeleton: SkeletonData; slotOf: Int32Array; bind?: { heads: Float64Array; tails: Float64Array } } {
  const joints = skin.joints;
  const n = joints.length;
  const slot = new Map<number, number>();
  joints.forEach((node, k) => slot.set(node, k));
  const jparent = joints.map((node) => {
    for (let p = parent[node], steps = 0; p >= 0 && steps <= nodes.length; p = parent[p], steps++) {
      const k = slot.get(p);
      if (k !== undefined) return k;
    }
    return -1;
  });
  // Stable topological order: the skin's own order whenever it already puts parents first.
  const order: number[] = [];
  const placed = new Uint8Array(n);
  const place = (k: number) => {
    const chain: number[] = [];
    for (let q = k; q >= 0 && !placed[q]; q = jparent[q]) chain.push(q);
    for (let c = chain.length - 1; c >= 0; c--) { placed[chain[c]] = 1; order.push(chain[c]); }
  };
  for (let k = 0; k < n; k++) place(k);
  const newIndex = new Int32Array(n);
  order.forEach((k, i) => { newIndex[k] = i; });
  if (order.some((k, i) => k !== i)) notes.push(`${name}: the skin lists joints before their parents; reordered parents first`);

  const names: string[] = [];
  const parents = new Int32Array(n);
  const heads = new Float64Array(3 * n);
  const tails = new Float64Array(3 * n).fill(NaN);
  const rotations = new Float64Array(4 * n);
  const used = new Set<string>();
  order.forEach((k, i) => {
    const node = joints[k];
    let nm = nodes[node].name || `joint${k}`;
    while (used.has(nm)) nm += '_';
    used.add(nm);
    names.push(nm);
    parents[i] = jparent[k] >= 0 ? newIndex[jparent[k]] : -1;
    const w = world[node];
    heads[3 * i] = w[12]; heads[3 * i + 1] = w[13]; heads[3 * i + 2] = w[14];
    rotations.set(rotationOf(skinMats[k]), 4 * i);
  });
  let tailFrom: Int32Array | undefined;
  let bind: { heads: Float64Array; tails: Float64Array } | undefined;
  if (bindHeads) {
    // Tails found in the bind pose and carried by each bone's skinning matrix: a leaf bone
    // then points where its bone turned, not along its parent's posed direction.
    const bh = new Float64Array(3 * n);
    order.forEach((k, i) => bh.set(bindHeads.subarray(3 * k, 3 * k + 3), 3 * i));
    tailFrom = fillTails(bh, parents, tails);
    bind = { heads: bh, tails: Float64Array.from(tails) };
    order.forEach((k, i) => {
      const m = skinMats[k];
      const x = tails[3 * i], y = tails[3 * i + 1], z = tails[3 * i + 2];
      tails[3 * i] = m[0] * x + m[4] * y + m[8] * z + m[12];
      tails[3 * i + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
      tails[3 * i + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
    });
  } else {
    tailFrom = fillTails(heads, parents, tails);
  }
  return { skeleton: { names, parents, heads, tails, rotations, ...(tailFrom && { tailFrom }) }, slotOf: newIndex, ...(bind && { bind }) };
}

/** The skin's joint nodes in skeleton order, with their transforms as the file has them. */
function skinRig(skin: GSkin, skeleton: SkeletonData, slotOf: Int32Array, nodes: GNode[], parent: Int32Array, world: Mat4[]): GltfRig {
  const n = skin.joints.length;
  const nodeOf = new Int32Array(n);
  skin.joints.forEach((node, k) => { nodeOf[slotOf[k]] = node; });
  const firstRoot = skeleton.parents.indexOf(-1);
  const frameNode = parent[nodeOf[firstRoot]];
  const frame = frameNode >= 0 ? world[frameNode] : identity();
  const inverseFrame = invertAffine(frame) ?? identity();
  const local = Array.from({ length: n }, (_, i): NodeTRS => {
    const node = nodes[nodeOf[i]];
    const p = skeleton.parents[i];
    const hangsFrom = p >= 0 ? nodeOf[p] : frameNode;
    if (parent[nodeOf[i]] === hangsFrom && !node.matrix) {
      return { translation: node.translation ?? [0, 0, 0], rotation: node.rotation ?? [0, 0, 0, 1], scale: node.scale ?? [1, 1, 1] };
    }
    // Other nodes between this joint and its parent joint (or a matrix): folded into one TRS.
    const above = p >= 0 ? invertAffine(world[nodeOf[p]]) ?? identity() : inverseFrame;
    return decompose(multiply(above, world[nodeOf[i]]));
  });
  return {
    names: skeleton.names, parents: skeleton.parents, local, rootFrame: Array.from(frame),
    ...(frameNode >= 0 && nodes[frameNode].name ? { rootFrameName: nodes[frameNode].name } : {}),
  };
}

// ---------------------------------------------------------------------------------------------
// Writing.

export interface GlbSkin {
  /**
   * The joints in the pose the mesh is in: a rig read from a glTF (its nodes' transforms kept,
   * so that the body's animations drive the mesh), or a skeleton (joints get no rotation).
   */
  skeleton: SkeletonData | GltfRig;
  /** 4 joint indices per vertex (into skeleton joints). */
  joints: Uint8Array | Uint16Array;
  /** 4 weights per vertex, summing to 1 (renormalized here). */
  weights: Float32Array;
}

export interface WriteGlbOptions {
  /** asset.generator (default "garment-fit"). */
  generator?: string;
  /** Mesh and node name (default "mesh"). */
  name?: string;
  copyright?: string;
  /** Write a NORMAL attribute (default true). */
  normals?: boolean;
  /** Rig the mesh: joint nodes, inverse bind matrices, JOINTS_0/WEIGHTS_0. */
  skin?: GlbSkin;
}

/**
 * Writes a binary glTF 2.0 file: one mesh of one triangle primitive, POSITION (float32, with
 * min/max), NORMAL, uint32 indices, pieces kept in mesh.extras.pieces; optionally a skin.
 */
export function writeGlb(mesh: MeshData, options: WriteGlbOptions = {}): Uint8Array {
  const n = mesh.positions.length / 3;
  const pos = Float32Array.from(mesh.positions);
  const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < n; i++) {
    for (let k = 0; k < 3; k++) {
      const v = pos[3 * i + k];
      if (v < min[k]) min[k] = v;
      if (v > max[k]) max[k] = v;
    }
  }
  const chunks: Uint8Array[] = [];
  const bufferViews: Record<string, number>[] = [];
  const accessors: Record<string, unknown>[] = [];
  let byteLength = 0;
  const addView = (data: ArrayBufferView, target?: number): number => {
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    const view: Record<string, number> = { buffer: 0, byteOffset: byteLength, byteLength: bytes.length };
    if (target) view.target = target;
    bufferViews.push(view);
    chunks.push(bytes);
    byteLength += bytes.length;
    const pad = (4 - (byteLength % 4)) % 4;
    if (pad) { chunks.push(new Uint8Array(pad)); byteLength += pad; }
    return bufferViews.length - 1;
  };
  const addAccessor = (a: Record<string, unknown>): number => { accessors.push(a); return accessors.length - 1; };

  const attributes: Record<string, number> = {};
  attributes.POSITION = addAccessor({ bufferView: addView(pos, 34962), componentType: 5126, count: n, type: 'VEC3', min, max });
  if (options.normals !== false) {
    attributes.NORMAL = addAccessor({ bufferView: addView(vertexNormals(mesh), 34962), componentType: 5126, count: n, type: 'VEC3' });
  }
  const name = options.name ?? 'mesh';
  const nodes: Record<string, unknown>[] = [{ name, mesh: 0 }];
  const sceneNodes = [0];
  const gltf: Record<string, unknown> = {};
  if (options.skin) {
    const { skeleton, joints, weights } = options.skin;
    const nj = skeleton.names.length;
    const rig = 'local' in skeleton ? skeleton : undefined;
    if (joints.length !== 4 * n || weights.length !== 4 * n) throw new Error('writeGlb: skin joints and weights need 4 values per vertex');
    const w = Float32Array.from(weights);
    for (let v = 0; v < n; v++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += w[4 * v + k];
      if (s > 0) for (let k = 0; k < 4; k++) w[4 * v + k] /= s;
    }
    const jointsOut = nj <= 256 ? Uint8Array.from(joints) : Uint16Array.from(joints);
    for (let i = 0; i < jointsOut.length; i++) {
      if (jointsOut[i] >= nj) throw new Error(`writeGlb: vertex ${Math.floor(i / 4)} uses joint ${jointsOut[i]}, but the skeleton has ${nj}`);
      if (w[i] === 0) jointsOut[i] = 0; // unused slots point at joint 0 (glTF-Validator warns otherwise)
    }
    attributes.JOINTS_0 = addAccessor({ bufferView: addView(jointsOut, 34962), componentType: nj <= 256 ? 5121 : 5123, count: n, type: 'VEC4' });
    attributes.WEIGHTS_0 = addAccessor({ bufferView: addView(w, 34962), componentType: 5126, count: n, type: 'VEC4' });
    const ibm = new Float32Array(16 * nj);
    const jointNodes: number[] = [];
    const armature = nodes.length;
    const frame = rig ? Float64Array.from(rig.rootFrame) : identity();
    nodes.push({ name: rig?.rootFrameName ?? 'Armature', children: [], ...(isIdentity(frame) ? {} : { matrix: Array.from(frame) }) });
    sceneNodes.push(armature);
    // Each joint bound where it is now: IBM = inverse of its world matrix, as a viewer finds it
    // from the nodes written here, so the mesh shows as given until the joints move.
    const jointWorld: Mat4[] = [];
    for (let j = 0; j < nj; j++) {
      const p = skeleton.parents[j];
      let trs: Record<string, number[]>;
      if (rig) {
        const l = rig.local[j];
        trs = { translation: l.translation, rotation: l.rotation, scale: l.scale };
        if (l.rotation.every((v, k) => v === (k === 3 ? 1 : 0))) delete trs.rotation;
        if (l.scale.every((v) => v === 1)) delete trs.scale;
        if (l.translation.every((v) => v === 0)) delete trs.translation;
      } else {
        const h = (skeleton as SkeletonData).heads;
        trs = { translation: p >= 0 ? [h[3 * j] - h[3 * p], h[3 * j + 1] - h[3 * p + 1], h[3 * j + 2] - h[3 * p + 2]] : [h[3 * j], h[3 * j + 1], h[3 * j + 2]] };
      }
      jointWorld.push(multiply(p >= 0 ? jointWorld[p] : frame, fromTRS(trs.translation, trs.rotation, trs.scale)));
      const inverse = invertAffine(jointWorld[j]);
      if (!inverse) throw new Error(`writeGlb: joint '${skeleton.names[j]}' has a singular transform`);
      ibm.set(inverse, 16 * j);
      jointNodes.push(nodes.length);
      nodes.push({ name: skeleton.names[j], ...trs });
    }
    for (let j = 0; j < nj; j++) {
      const p = skeleton.parents[j];
      const parentNode = nodes[p >= 0 ? jointNodes[p] : armature] as { children?: number[] };
      (parentNode.children ??= []).push(jointNodes[j]);
    }
    for (const node of nodes) if ((node as { children?: number[] }).children?.length === 0) delete (node as { children?: number[] }).children;
    const ibmAcc = addAccessor({ bufferView: addView(ibm), componentType: 5126, count: nj, type: 'MAT4' });
    gltf.skins = [{ inverseBindMatrices: ibmAcc, joints: jointNodes, skeleton: armature }];
    nodes[0].skin = 0;
  }
  const indicesAcc = addAccessor({ bufferView: addView(Uint32Array.from(mesh.indices), 34963), componentType: 5125, count: mesh.indices.length, type: 'SCALAR' });
  const gmesh: Record<string, unknown> = { name, primitives: [{ attributes, indices: indicesAcc, mode: 4 }] };
  if (mesh.pieces && mesh.pieces.length) gmesh.extras = { pieces: mesh.pieces.map((p) => ({ name: p.name, firstTriangle: p.firstTriangle, triangleCount: p.triangleCount })) };

  const asset: Record<string, string> = { version: '2.0', generator: options.generator ?? 'garment-fit' };
  if (options.copyright) asset.copyright = options.copyright;
  Object.assign(gltf, {
    asset, scene: 0, scenes: [{ nodes: sceneNodes }], nodes, meshes: [gmesh], accessors, bufferViews,
    buffers: [{ byteLength }],
  });
  // Key order: asset first reads best.
  const ordered: Record<string, unknown> = { asset };
  for (const [k, v] of Object.entries(gltf)) if (k !== 'asset') ordered[k] = v;
  const jsonBytes = new TextEncoder().encode(JSON.stringify(ordered));
  const jsonLen = Math.ceil(jsonBytes.length / 4) * 4;
  const total = 12 + 8 + jsonLen + 8 + byteLength;
  const out = new Uint8Array(total);
  const dv = new DataView(out.buffer);
  dv.setUint32(0, GLB_MAGIC, true);
  dv.setUint32(4, 2, true);
  dv.setUint32(8, total, true);
  dv.setUint32(12, jsonLen, true);
  dv.setUint32(16, CHUNK_JSON, true);
  out.set(jsonBytes, 20);
  out.fill(0x20, 20 + jsonBytes.length, 20 + jsonLen);
  let off = 20 + jsonLen;
  dv.setUint32(off, byteLength, true);
  dv.setUint32(off + 4, CHUNK_BIN, true);
  off += 8;
  for (const c of chunks) { out.set(c, off); off += c.length; }
  return out;
}
