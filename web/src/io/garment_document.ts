// A garment file read whole, so that its look survives the fit: every triangle primitive of a
// glTF scene (or every material group of an OBJ) goes into one fit mesh, and the fitted positions
// go back into the same document with everything else (UVs, colours, materials, textures,
// samplers, extensions) as the file had it. glTF parsing and writing is @gltf-transform/core's.
//
// The fit mesh holds each primitive's vertices as they are (a GLB splits a vertex wherever its
// UVs differ): the core welds coincident boundary vertices before fitting (weld.h), so seams
// between primitives and UV seams stay closed, and splits them back after.
import { Document, GLB_BUFFER, Logger, WebIO, type Accessor, type Node, type Primitive, type Texture } from '@gltf-transform/core';
import { KHRONOS_EXTENSIONS } from '@gltf-transform/extensions';
import { InputError, type FileInput, type GarmentPrimitiveMap, type MeshData, type MeshPiece } from './types';
import { MAX_VERTICES, countDegenerateTriangles } from './mesh_check';
import { invertAffine, type Mat4 } from './mat4';
import { objDocument, parseMtl } from './obj_document';
import { gltfExternalUris, looksLikeGlb, openContainer, triangleList } from './gltf_container';
import { parseObj, toBytes } from './obj';
import { vertexNormals } from './normals';

export type { GarmentPrimitiveMap };

/** A garment file read for the fit and kept for writing it back. */
export interface GarmentDocument {
  /** The fit mesh: world-space positions in the file's units, triangles, a piece per primitive. */
  mesh: MeshData;
  format: 'gltf' | 'obj';
  /** What was dropped or changed on reading, one line each. */
  notes: string[];
  /** Triangle primitives (glTF) or material groups (OBJ). */
  primitives: number;
  /**
   * A fresh copy of the file's glTF document, as read (an OBJ's is made from its faces,
   * materials and MTL): each write changes its own copy.
   */
  readonly open: () => Promise<Document>;
  readonly maps: GarmentPrimitiveMap[];
  /** The OBJ text as read (format 'obj'), to write an OBJ back with only positions changed. */
  readonly objText?: string;
}

export interface ReadGarmentOptions {
  /** Files a .gltf or .obj refers to (buffers, images, .mtl, textures), by the URI or name used there. */
  resources?: Record<string, Uint8Array>;
}

// A logger that keeps the library's warnings as notes instead of printing them.
class NoteLogger extends Logger {
  readonly lines: string[] = [];
  constructor() { super(Logger.Verbosity.WARN); }
  override warn(text: string): void { this.lines.push(text); }
  override error(text: string): void { this.lines.push(text); }
  override info(): void { /* quiet */ }
  override debug(): void { /* quiet */ }
}

function io(logger: Logger): WebIO {
  return new WebIO().setLogger(logger).registerExtensions(KHRONOS_EXTENSIONS);
}

const IMAGE_MAGIC: [string, number[]][] = [
  ['image/png', [0x89, 0x50, 0x4e, 0x47]], ['image/jpeg', [0xff, 0xd8, 0xff]],
  ['image/webp', [0x52, 0x49, 0x46, 0x46]], ['image/ktx2', [0xab, 0x4b, 0x54, 0x58]],
];

/** True when the bytes start like an image a viewer can decode. */
function looksLikeImage(b: Uint8Array | null | undefined): boolean {
  return !!b && b.length > 8 && IMAGE_MAGIC.some(([, m]) => m.every((v, i) => b[i] === v));
}

/** Reads a garment .glb, .gltf or .obj given its name (format and messages) and its bytes. */
export async function readGarmentDocument(name: string, input: FileInput, options: ReadGarmentOptions = {}): Promise<GarmentDocument> {
  const ext = (/\.([^./\\]+)$/.exec(name)?.[1] ?? '').toLowerCase();
  const bytes = toBytes(input);
  const resources = options.resources ?? {};
  if (ext === 'obj' && !looksLikeGlb(bytes)) {
    const parsed = parseObj(bytes, name, { look: true });
    const made = objDocument(parsed, name, resources);
    return {
      mesh: withoutLook(parsed), format: 'obj', notes: made.notes, primitives: made.maps.length, maps: made.maps,
      objText: new TextDecoder().decode(bytes), open: async () => objDocument(parsed, name, resources).document,
    };
  }
  if (ext !== 'glb' && ext !== 'gltf' && !looksLikeGlb(bytes)) {
    throw new InputError(`${name}: unsupported garment format '${ext ? '.' + ext : '(no extension)'}' (use .obj, .glb or .gltf)`);
  }
  const jsonDoc = gltfJson(bytes, name, resources);
  const open = async (logger = new NoteLogger()) => normalise(await readDocument(jsonDoc, name, logger));
  const logger = new NoteLogger();
  const doc = await open(logger);
  return { ...fromDocument(doc, name, logger.lines.map((l) => `${name}: ${l}`)), format: 'gltf', open: () => open() };
}

function withoutLook(mesh: MeshData): MeshData {
  return { positions: mesh.positions, indices: mesh.indices, ...(mesh.pieces && { pieces: mesh.pieces }) };
}

interface JsonDoc {
  json: { buffers?: { uri?: string }[]; images?: { uri?: string }[]; extensionsUsed?: string[]; extensionsRequired?: string[]; asset?: { version?: string } };
  resources: Record<string, Uint8Array>;
  /** Images the file refers to that were not given. */
  missingImages: string[];
}

// The file's JSON and binary resources, checked: the parts of reading that can fail on bad input.
function gltfJson(bytes: Uint8Array, name: string, resources: Record<string, Uint8Array>): JsonDoc {
  // The container (GLB chunks or JSON text, glTF 2.0 only) is opened as for a body.
  const { doc, bin: binary } = openContainer(bytes, name);
  const json = doc as JsonDoc['json'];
  const known = new Set(KHRONOS_EXTENSIONS.map((e) => e.EXTENSION_NAME));
  for (const e of json.extensionsRequired ?? []) {
    if (e === 'KHR_draco_mesh_compression') throw new InputError(`${name} is Draco-compressed (KHR_draco_mesh_compression): decompress it first, e.g. gltf-transform cp --decompress`);
    if (!known.has(e)) throw new InputError(`${name} requires the glTF extension ${e}, which garment-fit does not read`);
  }
  const out: JsonDoc = { json, resources: {}, missingImages: [] };
  if (binary) out.resources['@glb.bin'] = binary;
  (json.buffers ?? []).forEach((b, i) => {
    if (!b.uri) {
      if (!binary && i === 0) throw new InputError(`${name}: buffer 0 has no uri and there is no GLB binary chunk`);
      return;
    }
    if (b.uri.startsWith('data:')) return;
    const file = resources[b.uri] ?? resources[decodeUri(b.uri)];
    if (!file) throw new InputError(`${name} refers to the external file '${b.uri}', which was not given (give the .bin beside the .gltf, or use a .glb)`);
    out.resources[b.uri] = file;
  });
  for (const img of json.images ?? []) {
    if (!img.uri || img.uri.startsWith('data:')) continue;
    const file = resources[img.uri] ?? resources[decodeUri(img.uri)];
    if (file) out.resources[img.uri] = file;
    else { out.missingImages.push(img.uri); out.resources[img.uri] = new Uint8Array(0); }
  }
  return out;
}

/** A URI's %-escapes decoded, or the URI as it is when they are malformed. */
export function decodeUri(uri: string): string {
  try { return decodeURIComponent(uri); } catch { return uri; }
}

async function readDocument(jsonDoc: JsonDoc, name: string, logger: NoteLogger): Promise<Document> {
  const known = new Set(KHRONOS_EXTENSIONS.map((e) => e.EXTENSION_NAME));
  const unknown = (jsonDoc.json.extensionsUsed ?? []).filter((e) => !known.has(e));
  if (unknown.length) logger.lines.push(`extension${unknown.length > 1 ? 's' : ''} ${unknown.join(', ')} not kept (not read by garment-fit)`);
  // The library's reader takes the GLB's binary chunk under its own key.
  const resources: Record<string, Uint8Array> = {};
  for (const [k, v] of Object.entries(jsonDoc.resources)) resources[k === '@glb.bin' ? GLB_BUFFER : k] = v;
  let doc: Document;
  try {
    doc = await io(logger).readJSON({ json: jsonDoc.json as never, resources: resources as never });
  } catch (e) {
    throw new InputError(`${name}: ${e instanceof Error ? e.message : String(e)}`);
  }
  dropBrokenTextures(doc, jsonDoc.missingImages, logger);
  return doc;
}

function dropBrokenTextures(doc: Document, missing: string[], logger: NoteLogger): void {
  const dropped: string[] = [];
  for (const t of doc.getRoot().listTextures()) {
    if (looksLikeImage(t.getImage())) continue;
    dropped.push(textureLabel(t, missing));
    t.dispose();
  }
  if (dropped.length) logger.lines.push(`texture${dropped.length > 1 ? 's' : ''} ${dropped.join(', ')} dropped (image missing or not a PNG, JPEG, WebP or KTX2)`);
}

function textureLabel(t: Texture, missing: string[]): string {
  const uri = t.getURI();
  if (uri && missing.includes(uri)) return `'${uri}' (file not given)`;
  return `'${uri || t.getName() || 'embedded image'}'`;
}

/** The scene's nodes, parents first. */
function sceneNodes(doc: Document): Node[] {
  const root = doc.getRoot();
  const scene = root.getDefaultScene() ?? root.listScenes()[0];
  const nodes: Node[] = [];
  const visit = (n: Node) => { nodes.push(n); n.listChildren().forEach(visit); };
  if (scene) scene.listChildren().forEach(visit);
  else root.listNodes().filter((n) => !n.getParentNode()).forEach(visit);
  return nodes;
}

// A mesh used by several nodes is copied for each further node, so that every instance fits
// (and is written) on its own. The same every time: the maps of the first read hold for all.
function normalise(doc: Document): Document {
  const seen = new Set<unknown>();
  for (const node of sceneNodes(doc)) {
    const mesh = node.getMesh();
    if (!mesh) continue;
    if (seen.has(mesh)) node.setMesh(mesh.clone());
    seen.add(node.getMesh());
  }
  return doc;
}

// Collects the scene's triangle primitives into one fit mesh.
function fromDocument(doc: Document, name: string, notes: string[]): Omit<GarmentDocument, 'format' | 'open'> {
  const root = doc.getRoot();
  const nodes = sceneNodes(doc);
  let skipped = 0, morphs = 0, skinned = 0;
  const parts: { prim: Primitive; meshIndex: number; primIndex: number; world: Mat4; label: string }[] = [];
  for (const node of nodes) {
    const mesh = node.getMesh();
    if (!mesh) continue;
    if (node.getSkin()) skinned++;
    const world = Float64Array.from(node.getWorldMatrix());
    mesh.listPrimitives().forEach((prim, pi) => {
      const mode = prim.getMode();
      if (mode !== 4 && mode !== 5 && mode !== 6) { skipped++; return; }
      if (!prim.getAttribute('POSITION')) { skipped++; return; }
      if (prim.listTargets().length) morphs++;
      parts.push({ prim, meshIndex: -1, primIndex: pi, world, label: `${mesh.getName() || node.getName() || 'mesh'} ${pi}` });
    });
  }
  if (skipped) notes.push(`${name}: ${skipped} point, line or position-less primitives left as they are (not fitted)`);
  if (morphs) notes.push(`${name}: morph targets kept but not fitted (they no longer match the fitted shape)`);
  if (skinned) notes.push(`${name}: the garment's own skin is ignored; fitted as modelled`);
  const meshList = root.listMeshes();
  for (const p of parts) p.meshIndex = meshList.indexOf(p.prim.listParents().find((x) => meshList.includes(x as never)) as never);

  let nv = 0;
  for (const p of parts) nv += p.prim.getAttribute('POSITION')!.getCount();
  if (parts.length === 0 || nv === 0) throw new InputError(`${name} has no triangle mesh`);
  if (nv > MAX_VERTICES) throw new InputError(`${name} has ${nv} vertices, more than the limit of ${MAX_VERTICES}`);
  const positions = new Float64Array(3 * nv);
  const triangles: Uint32Array[] = [];
  const pieces: MeshPiece[] = [];
  const maps: GarmentPrimitiveMap[] = [];
  let base = 0, firstTriangle = 0;
  const v = [0, 0, 0];
  for (const p of parts) {
    const pos = p.prim.getAttribute('POSITION') as Accessor;
    const n = pos.getCount();
    const w = p.world;
    for (let i = 0; i < n; i++) {
      pos.getElement(i, v);
      const o = 3 * (base + i);
      positions[o] = w[0] * v[0] + w[4] * v[1] + w[8] * v[2] + w[12];
      positions[o + 1] = w[1] * v[0] + w[5] * v[1] + w[9] * v[2] + w[13];
      positions[o + 2] = w[2] * v[0] + w[6] * v[1] + w[10] * v[2] + w[14];
    }
    const tris = primitiveTriangles(p.prim, n, base, `${name}: primitive '${p.label}'`);
    triangles.push(tris);
    pieces.push({ name: p.label, firstTriangle, triangleCount: tris.length / 3 });
    maps.push({ mesh: p.meshIndex, primitive: p.primIndex, fitVertex: Uint32Array.from({ length: n }, (_, i) => base + i), world: Array.from(w) });
    base += n;
    firstTriangle += tris.length / 3;
  }
  for (let i = 0; i < positions.length; i++) {
    if (!Number.isFinite(positions[i])) throw new InputError(`${name}: vertex ${Math.floor(i / 3)} has a non-finite coordinate`);
  }
  const indices = new Uint32Array(3 * firstTriangle);
  let o = 0;
  for (const t of triangles) { indices.set(t, o); o += t.length; }
  if (indices.length === 0) throw new InputError(`${name} has no triangles`);
  if (countDegenerateTriangles(positions, indices) === indices.length / 3) throw new InputError(`${name}: all ${indices.length / 3} triangles have zero area`);
  const mesh: MeshData = { positions, indices, ...(pieces.length >= 2 && { pieces }) };
  return { mesh, notes, primitives: parts.length, maps };
}

/** The primitive's triangles as fit-mesh indices (strips and fans unrolled). */
function primitiveTriangles(prim: Primitive, n: number, base: number, where: string): Uint32Array {
  const acc = prim.getIndices();
  const idx = acc ? acc.getArray()! : Uint32Array.from({ length: n }, (_, i) => i);
  for (let i = 0; i < idx.length; i++) if (idx[i] >= n) throw new InputError(`${where}: index ${idx[i]} is out of range (${n} vertices)`);
  return triangleList(idx, prim.getMode(), base);
}

export interface GarmentSkin {
  /** Adds the skin's joints to the document; returns the skin and where positions are bound. */
  attach(doc: Document): import('@gltf-transform/core').Skin;
  /** 4 joint indices and 4 weights per fit vertex. */
  joints: Uint8Array | Uint16Array;
  weights: Float32Array;
}

export interface WriteGarmentOptions {
  /** Rig the garment: its positions are then taken as they are (the skin's bind space). */
  skin?: GarmentSkin;
}

/**
 * The garment as a GLB with `positions` (fit-mesh order, the fit mesh's units) in place of its
 * own. Normals and tangents are recomputed where the file had them (smooth across seams);
 * every other attribute, the materials, textures, samplers and images are as read.
 */
export async function writeGarmentGlb(g: GarmentDocument, positions: Float64Array, options: WriteGarmentOptions = {}): Promise<Uint8Array> {
  if (positions.length !== g.mesh.positions.length) throw new Error(`writeGarmentGlb: ${positions.length / 3} positions for a garment of ${g.mesh.positions.length / 3} vertices`);
  const doc = await g.open();
  const root = doc.getRoot();
  const meshes = root.listMeshes();
  const buffer = root.listBuffers()[0] ?? doc.createBuffer();
  // One buffer in a GLB: a .gltf's several buffers are merged.
  for (const a of root.listAccessors()) a.setBuffer(buffer);
  for (const b of root.listBuffers()) if (b !== buffer) b.dispose();
  buffer.setURI('');
  const normals = smoothNormals({ positions, indices: g.mesh.indices });
  const skin = options.skin?.attach(doc);
  const skinnedNodes = new Set<Node>();
  for (const map of g.maps) {
    const mesh = meshes[map.mesh];
    const prim = mesh.listPrimitives()[map.primitive];
    const n = map.fitVertex.length;
    // Rigged: positions stay in the skin's bind space, which glTF takes instead of the node's.
    const inverse = skin ? undefined : invertAffine(Float64Array.from(map.world));
    const pos = new Float32Array(3 * n), nor = new Float32Array(3 * n);
    for (let i = 0; i < n; i++) {
      const f = 3 * map.fitVertex[i];
      const x = positions[f], y = positions[f + 1], z = positions[f + 2];
      if (inverse) {
        const m = inverse;
        pos[3 * i] = m[0] * x + m[4] * y + m[8] * z + m[12];
        pos[3 * i + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
        pos[3 * i + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
      } else { pos[3 * i] = x; pos[3 * i + 1] = y; pos[3 * i + 2] = z; }
      // Normals go back by the inverse transpose of the world matrix (= transpose of inverse).
      const nx = normals[f], ny = normals[f + 1], nz = normals[f + 2];
      let a = nx, b = ny, c = nz;
      if (inverse) {
        const m = inverse;
        a = m[0] * nx + m[1] * ny + m[2] * nz; b = m[4] * nx + m[5] * ny + m[6] * nz; c = m[8] * nx + m[9] * ny + m[10] * nz;
      }
      const len = Math.hypot(a, b, c) || 1;
      nor[3 * i] = a / len; nor[3 * i + 1] = b / len; nor[3 * i + 2] = c / len;
    }
    replaceAttribute(doc, prim, 'POSITION', pos, 'VEC3', buffer);
    if (prim.getAttribute('NORMAL')) replaceAttribute(doc, prim, 'NORMAL', nor, 'VEC3', buffer);
    const uv = prim.getAttribute('TEXCOORD_0');
    if (prim.getAttribute('TANGENT') && uv) {
      replaceAttribute(doc, prim, 'TANGENT', vertexTangents(pos, nor, uv, prim, n), 'VEC4', buffer);
    }
    if (skin && options.skin) {
      const { joints, weights } = options.skin;
      const nj = skin.listJoints().length;
      const j = nj <= 256 ? new Uint8Array(4 * n) : new Uint16Array(4 * n);
      const w = new Float32Array(4 * n);
      for (let i = 0; i < n; i++) {
        const f = 4 * map.fitVertex[i];
        let s = 0;
        for (let k = 0; k < 4; k++) s += weights[f + k];
        for (let k = 0; k < 4; k++) {
          w[4 * i + k] = s > 0 ? weights[f + k] / s : 0;
          // Unused slots point at joint 0 (glTF-Validator warns otherwise).
          j[4 * i + k] = w[4 * i + k] > 0 ? joints[f + k] : 0;
        }
      }
      replaceAttribute(doc, prim, 'JOINTS_0', j, 'VEC4', buffer);
      replaceAttribute(doc, prim, 'WEIGHTS_0', w, 'VEC4', buffer);
      for (const node of mesh.listParents()) if (node.propertyType === 'Node') skinnedNodes.add(node as Node);
    }
  }
  if (skin) {
    // glTF ignores a skinned mesh node's transform; keep such nodes at the scene root.
    const scene = root.getDefaultScene() ?? root.listScenes()[0] ?? doc.createScene();
    for (const node of skinnedNodes) {
      const parent = node.getParentNode();
      if (parent) parent.removeChild(node);
      for (const s of root.listScenes()) if (s.listChildren().includes(node)) s.removeChild(node);
      node.setMatrix([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]);
      node.setSkin(skin);
      scene.addChild(node);
    }
  }
  for (const a of root.listAccessors()) if (a.listParents().length <= 1) a.dispose(); // only the root left
  const out = await io(new NoteLogger()).writeBinary(doc);
  return out;
}

function replaceAttribute(doc: Document, prim: Primitive, semantic: string, array: Float32Array | Uint8Array | Uint16Array, type: 'VEC3' | 'VEC4', buffer: import('@gltf-transform/core').Buffer): void {
  const accessor = doc.createAccessor().setType(type).setArray(array).setBuffer(buffer);
  prim.setAttribute(semantic, accessor);
}

/** Area-weighted normals, the same for vertices that sit at one place (seams stay smooth). */
export function smoothNormals(mesh: MeshData): Float32Array {
  const raw = vertexNormals(mesh);
  const p = mesh.positions, n = p.length / 3;
  const groups = new Map<string, number[]>();
  for (let i = 0; i < n; i++) {
    const key = `${p[3 * i]},${p[3 * i + 1]},${p[3 * i + 2]}`;
    const g = groups.get(key);
    if (g) g.push(i); else groups.set(key, [i]);
  }
  const out = new Float32Array(3 * n);
  for (const g of groups.values()) {
    let x = 0, y = 0, z = 0;
    for (const i of g) { x += raw[3 * i]; y += raw[3 * i + 1]; z += raw[3 * i + 2]; }
    const len = Math.hypot(x, y, z);
    for (const i of g) {
      if (len > 0) { out[3 * i] = x / len; out[3 * i + 1] = y / len; out[3 * i + 2] = z / len; } else out[3 * i + 1] = 1;
    }
  }
  return out;
}

/** Per-vertex tangents from the UV gradients (w: handedness), orthogonal to the normals. */
function vertexTangents(pos: Float32Array, nor: Float32Array, uvAccessor: Accessor, prim: Primitive, n: number): Float32Array {
  const uv = new Float64Array(2 * n);
  const e = [0, 0];
  for (let i = 0; i < n; i++) { uvAccessor.getElement(i, e); uv[2 * i] = e[0]; uv[2 * i + 1] = e[1]; }
  const tris = primitiveTriangles(prim, n, 0, 'tangents');
  const t = new Float64Array(3 * n), b = new Float64Array(3 * n);
  for (let k = 0; k < tris.length; k += 3) {
    const i0 = tris[k], i1 = tris[k + 1], i2 = tris[k + 2];
    const x1 = pos[3 * i1] - pos[3 * i0], y1 = pos[3 * i1 + 1] - pos[3 * i0 + 1], z1 = pos[3 * i1 + 2] - pos[3 * i0 + 2];
    const x2 = pos[3 * i2] - pos[3 * i0], y2 = pos[3 * i2 + 1] - pos[3 * i0 + 1], z2 = pos[3 * i2 + 2] - pos[3 * i0 + 2];
    const s1 = uv[2 * i1] - uv[2 * i0], t1 = uv[2 * i1 + 1] - uv[2 * i0 + 1];
    const s2 = uv[2 * i2] - uv[2 * i0], t2 = uv[2 * i2 + 1] - uv[2 * i0 + 1];
    const d = s1 * t2 - s2 * t1;
    if (Math.abs(d) < 1e-20) continue;
    const r = 1 / d;
    const tx = (t2 * x1 - t1 * x2) * r, ty = (t2 * y1 - t1 * y2) * r, tz = (t2 * z1 - t1 * z2) * r;
    const bx = (s1 * x2 - s2 * x1) * r, by = (s1 * y2 - s2 * y1) * r, bz = (s1 * z2 - s2 * z1) * r;
    for (const i of [i0, i1, i2]) {
      t[3 * i] += tx; t[3 * i + 1] += ty; t[3 * i + 2] += tz;
      b[3 * i] += bx; b[3 * i + 1] += by; b[3 * i + 2] += bz;
    }
  }
  const out = new Float32Array(4 * n);
  for (let i = 0; i < n; i++) {
    const nx = nor[3 * i], ny = nor[3 * i + 1], nz = nor[3 * i + 2];
    let tx = t[3 * i], ty = t[3 * i + 1], tz = t[3 * i + 2];
    const dot = nx * tx + ny * ty + nz * tz;
    tx -= nx * dot; ty -= ny * dot; tz -= nz * dot; // Gram-Schmidt
    let len = Math.hypot(tx, ty, tz);
    if (!(len > 1e-12)) {
      // No UV gradient here: any unit vector orthogonal to the normal.
      if (Math.abs(nx) < 0.9) { tx = 0; ty = -nz; tz = ny; } else { tx = nz; ty = 0; tz = -nx; }
      len = Math.hypot(tx, ty, tz) || 1;
    }
    const cx = ny * tz - nz * ty, cy = nz * tx - nx * tz, cz = nx * ty - ny * tx;
    const w = cx * b[3 * i] + cy * b[3 * i + 1] + cz * b[3 * i + 2] < 0 ? -1 : 1;
    out[4 * i] = tx / len; out[4 * i + 1] = ty / len; out[4 * i + 2] = tz / len; out[4 * i + 3] = w;
  }
  return out;
}

/** How the primitives of any GLB that writeGarmentGlb(g, ...) writes map to fit vertices. */
export function garmentGlbMaps(g: GarmentDocument): GarmentPrimitiveMap[] {
  return g.maps;
}

/** A garment given as a bare mesh (no file): a document of one plain primitive. */
export function garmentFromMesh(mesh: MeshData, name: string): GarmentDocument {
  const build = (): Document => {
    const doc = new Document();
    const buffer = doc.createBuffer();
    const n = mesh.positions.length / 3;
    const prim = doc.createPrimitive()
      .setAttribute('POSITION', doc.createAccessor().setType('VEC3').setArray(Float32Array.from(mesh.positions)).setBuffer(buffer))
      .setAttribute('NORMAL', doc.createAccessor().setType('VEC3').setArray(vertexNormals(mesh)).setBuffer(buffer))
      .setIndices(doc.createAccessor().setType('SCALAR').setArray(n < 65536 ? Uint16Array.from(mesh.indices) : Uint32Array.from(mesh.indices)).setBuffer(buffer));
    const gmesh = doc.createMesh(name).addPrimitive(prim);
    if (mesh.pieces?.length) gmesh.setExtras({ pieces: mesh.pieces.map((p) => ({ ...p })) });
    doc.createScene().addChild(doc.createNode(name).setMesh(gmesh));
    return doc;
  };
  const n = mesh.positions.length / 3;
  return {
    mesh, format: 'gltf', notes: [], primitives: 1, open: async () => build(),
    maps: [{ mesh: 0, primitive: 0, fitVertex: Uint32Array.from({ length: n }, (_, i) => i), world: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1] }],
  };
}

/**
 * The files a garment refers to: a .gltf's buffers and images, an OBJ's .mtl files and their
 * `map_Kd` textures, each fetched with `read` (undefined for a file that is not there).
 */
export async function garmentResources(name: string, input: FileInput,
  read: (ref: string) => Promise<Uint8Array | undefined>): Promise<Record<string, Uint8Array>> {
  const ext = (/\.([^./\\]+)$/.exec(name)?.[1] ?? '').toLowerCase();
  const bytes = toBytes(input);
  const out: Record<string, Uint8Array> = {};
  const take = async (refs: string[]) => {
    const files = await Promise.all(refs.map((r) => read(r).catch(() => undefined)));
    refs.forEach((r, i) => { if (files[i]) out[r] = files[i]!; });
  };
  if (ext === 'gltf' && !looksLikeGlb(bytes)) await take(gltfExternalUris(bytes, name));
  else if (ext === 'obj' && !looksLikeGlb(bytes)) {
    // The .mtl files as the OBJ reader reads them; a broken OBJ has none here, and its reading
    // (readGarmentDocument) says what is wrong.
    let libs: string[] = [];
    try { libs = parseObj(bytes, name, { look: true }).look!.mtllibs; } catch { /* reported when read */ }
    await take(libs);
    const maps = libs.flatMap((l) => (out[l] ? parseMtl(new TextDecoder().decode(out[l])) : []).flatMap((m) => (m.diffuseMap ? [m.diffuseMap] : [])));
    await take([...new Set(maps)]);
  }
  return out;
}
