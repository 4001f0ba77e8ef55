// glTF 2.0 reading of a body (.glb, or .gltf with data: or caller-supplied buffers): one mesh,
// all its triangle primitives. A skinned body comes out in its pose (linear blend skinning as
// three.js shows it) with the skin's joints as its skeleton. Garments are read whole, with their
// look, by garment_document.ts; the container and accessors are gltf_container.ts, the skin
// gltf_skin.ts, writing glb_write.ts.
import { InputError, type BindPose, type FileInput, type MeshData, type MeshPiece, type SkeletonData } from './types';
import { countDegenerateTriangles, MAX_VERTICES } from './mesh_check';
import { fromTRS, identity, invertAffine, isIdentity, multiply, type Mat4 } from './mat4';
import { coincidentVertices, mergeVertices } from './weld_coincident';
import { GltfAccessors, openContainer, triangleList, type ExternalBuffers, type GDoc, type GMesh, type GPrimitive, type GSkin } from './gltf_container';
import { skinRig, skinSkeleton, type BodySkin } from './gltf_skin';

export { gltfExternalUris } from './gltf_container';
export type { BindPose };
export type { BodySkin, GltfRig } from './gltf_skin';
export type { NodeTRS } from './mat4';

export interface ReadGltfOptions {
  /** Contents of external buffer files, keyed by the URI exactly as the .gltf writes it. */
  externalBuffers?: ExternalBuffers;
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
  const rd = new GltfAccessors(doc, name, bin, options.externalBuffers);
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
  const posing = skin ? skinPosing(rd, skin, skinIdx!, world, nodes.length) : undefined;
  const meshWorld = nodeIdx !== undefined ? world[nodeIdx] : identity();

  const read = readPrimitives(rd, gmesh, meshName, posing?.skinMats, meshWorld);
  const { counts } = read;
  if (counts.skipped) notes.push(`${name}: ${counts.skipped} point or line primitives ignored`);
  if (counts.morphs) notes.push(`${name}: morph targets ignored (the mesh is read without them)`);
  if (counts.rigidPrims) notes.push(`${name}: ${counts.rigidPrims} primitives of the skinned mesh have no JOINTS_0/WEIGHTS_0; taken unposed`);
  if (counts.unweighted) notes.push(`${name}: ${counts.unweighted} vertices have zero skin weights; kept in the bind pose`);

  const positions = concatenated(read.posChunks, (n) => new Float64Array(n));
  const indices = concatenated(read.triChunks, (n) => new Uint32Array(n));
  const nv = positions.length / 3, ntri = indices.length;
  if (nv === 0) fail(`mesh '${meshName}' has no vertices`);
  if (ntri === 0) fail(`mesh '${meshName}' has no triangles`);
  for (let i = 0; i < positions.length; i++) {
    if (!Number.isFinite(positions[i])) fail(`mesh '${meshName}': vertex ${Math.floor(i / 3)} has a non-finite coordinate`);
  }
  if (countDegenerateTriangles(positions, indices) === ntri / 3) fail(`mesh '${meshName}': all ${ntri / 3} triangles have zero area`);
  const mesh: MeshData = { positions, indices };
  const pieces = piecesFromExtras(gmesh.extras?.pieces, ntri / 3);
  if (pieces) mesh.pieces = pieces;
  else if (read.primPieces.length >= 2) {
    let first = 0;
    mesh.pieces = read.primPieces.map((p) => { const r = { name: p.name, firstTriangle: first, triangleCount: p.count }; first += p.count; return r; });
  }

  const result: GltfReadResult = { mesh, meshName, notes };
  if (skin && posing) {
    const { skeleton, slotOf, bind } = skinSkeleton(skin, nodes, parent, world, posing.skinMats, posing.bindHeads, notes, name);
    result.skeleton = skeleton;
    if (bind && read.bindChunks.length === read.posChunks.length) {
      result.bindPose = { positions: concatenated(read.bindChunks, (n) => new Float64Array(n)), ...bind };
    }
    if (read.weightChunks.length === read.posChunks.length && !counts.unweighted) {
      const joints = new Uint16Array(4 * nv), weights = new Float32Array(4 * nv);
      let o = 0;
      for (const c of read.weightChunks) {
        for (let i = 0; i < c.j.length; i++) joints[o + i] = c.w[i] > 0 ? slotOf[c.j[i]] : 0;
        weights.set(c.w, o);
        o += c.j.length;
      }
      result.skin = { rig: skinRig(skin, skeleton, slotOf, nodes, parent, world), weights: { joints, weights } };
    }
  }
  return weldSeams(result, name);
}

/** Chunks of one typed array kind, end to end. */
function concatenated<T extends Float64Array | Uint32Array>(chunks: T[], make: (n: number) => T): T {
  const out = make(chunks.reduce((s, c) => s + c.length, 0));
  let o = 0;
  for (const c of chunks) { out.set(c, o); o += c.length; }
  return out;
}

/** Skinning matrices J_k * IBM_k of a skin, and its joints' bind-pose positions (from the IBMs). */
function skinPosing(rd: GltfAccessors, skin: GSkin, skinIdx: number, world: Mat4[], nodeCount: number): { skinMats: Mat4[]; bindHeads?: Float64Array } {
  if (!Array.isArray(skin.joints) || skin.joints.length === 0) rd.fail(`skin ${skinIdx} has no joints`);
  for (const j of skin.joints) if (!Number.isInteger(j) || j < 0 || j >= nodeCount) rd.fail(`skin ${skinIdx} has a joint ${j} that is not a node`);
  let ibm: Float64Array | undefined;
  if (skin.inverseBindMatrices !== undefined) {
    const a = rd.accessor(skin.inverseBindMatrices, 'inverse bind matrices');
    if (a.ncomp !== 16 || a.count < skin.joints.length) rd.fail(`skin ${skinIdx}: the inverse bind matrices are not ${skin.joints.length} MAT4`);
    ibm = a.data;
  }
  const skinMats = skin.joints.map((j, k) => (ibm ? multiply(world[j], ibm.subarray(16 * k, 16 * k + 16)) : world[j]));
  let bindHeads: Float64Array | undefined;
  if (ibm) {
    bindHeads = new Float64Array(3 * skin.joints.length);
    for (let k = 0; k < skin.joints.length && bindHeads; k++) {
      const inv = invertAffine(ibm.subarray(16 * k, 16 * k + 16));
      if (inv) bindHeads.set([inv[12], inv[13], inv[14]], 3 * k);
      else bindHeads = undefined;
    }
  }
  return { skinMats, ...(bindHeads && { bindHeads }) };
}

/** What the triangle primitives of one mesh hold, chunk by chunk (one per vertex set). */
interface PrimitivesRead {
  posChunks: Float64Array[];
  bindChunks: Float64Array[];
  weightChunks: { j: Uint16Array; w: Float32Array }[];
  triChunks: Uint32Array[];
  primPieces: { name: string; count: number }[];
  counts: { unweighted: number; rigidPrims: number; morphs: number; skipped: number };
}

/** Reads every triangle primitive of a mesh; primitives sharing the same attribute accessors share vertices. */
function readPrimitives(rd: GltfAccessors, gmesh: GMesh, meshName: string, skinMats: Mat4[] | undefined, meshWorld: Mat4): PrimitivesRead {
  const doc = rd.doc;
  const vertexSets = new Map<string, number>();
  const r: PrimitivesRead = { posChunks: [], bindChunks: [], weightChunks: [], triChunks: [], primPieces: [], counts: { unweighted: 0, rigidPrims: 0, morphs: 0, skipped: 0 } };
  let nv = 0;
  gmesh.primitives.forEach((prim, pi) => {
    const what = `mesh '${meshName}' primitive ${pi}`;
    const mode = prim.mode ?? 4;
    if (mode < 4 || mode > 6) { r.counts.skipped++; return; }
    const posAcc = prim.attributes?.POSITION;
    if (posAcc === undefined) rd.fail(`${what} has no POSITION`);
    if (prim.targets && prim.targets.length) r.counts.morphs++;
    const jointSets: number[] = [];
    for (let s = 0; prim.attributes[`JOINTS_${s}`] !== undefined && prim.attributes[`WEIGHTS_${s}`] !== undefined; s++) jointSets.push(s);
    const key = JSON.stringify([posAcc, ...jointSets.map((s) => [prim.attributes[`JOINTS_${s}`], prim.attributes[`WEIGHTS_${s}`]])]);
    let base = vertexSets.get(key);
    const count = doc.accessors?.[posAcc]?.count;
    if (typeof count === 'number' && nv + count > MAX_VERTICES && base === undefined) {
      rd.fail(`mesh '${meshName}' has more than ${MAX_VERTICES} vertices (the limit)`);
    }
    const pos = rd.accessor(posAcc, `${what} POSITION`);
    if (pos.ncomp !== 3) rd.fail(`${what}: POSITION is not VEC3`);
    if (base === undefined) {
      base = nv;
      vertexSets.set(key, base);
      if (skinMats && jointSets.length > 0) {
        const sets = jointSets.map((s) => ({
          j: rd.accessor(prim.attributes[`JOINTS_${s}`], `${what} JOINTS_${s}`),
          w: rd.accessor(prim.attributes[`WEIGHTS_${s}`], `${what} WEIGHTS_${s}`),
        }));
        const posed = skinnedPositions(rd, pos, sets, skinMats, what);
        r.counts.unweighted += posed.unweighted;
        r.posChunks.push(posed.positions);
        r.weightChunks.push(posed.top);
        r.bindChunks.push(pos.data.subarray(0, 3 * pos.count));
      } else {
        if (skinMats) r.counts.rigidPrims++;
        r.posChunks.push(transformed(pos.data.subarray(0, 3 * pos.count), skinMats ? identity() : meshWorld));
      }
      nv += pos.count;
    }
    const tris = primitiveTriangles(rd, prim, mode, pos.count, base, what);
    r.triChunks.push(tris);
    r.primPieces.push({ name: `${meshName} ${pi}`, count: tris.length / 3 });
  });
  return r;
}

/** Points (3 per entry) placed by an affine matrix: a copy. */
function transformed(p: Float64Array, m: Mat4): Float64Array {
  if (isIdentity(m)) return Float64Array.from(p);
  const out = new Float64Array(p.length);
  for (let v = 0; v < p.length / 3; v++) {
    const x = p[3 * v], y = p[3 * v + 1], z = p[3 * v + 2];
    out[3 * v] = m[0] * x + m[4] * y + m[8] * z + m[12];
    out[3 * v + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
    out[3 * v + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
  }
  return out;
}

type Accessed = { data: Float64Array; count: number; ncomp: number };

/**
 * Vertices posed by linear blend skinning over every JOINTS_n/WEIGHTS_n set, and each vertex's
 * four largest weights of all sets (for a rig of what is fitted onto the body).
 */
function skinnedPositions(rd: GltfAccessors, pos: Accessed, sets: { j: Accessed; w: Accessed }[], skinMats: Mat4[], what: string):
  { positions: Float64Array; top: { j: Uint16Array; w: Float32Array }; unweighted: number } {
  for (const st of sets) {
    if (st.j.ncomp !== 4 || st.w.ncomp !== 4 || st.j.count < pos.count || st.w.count < pos.count) rd.fail(`${what}: JOINTS/WEIGHTS must be VEC4 with one per vertex`);
  }
  const nj = skinMats.length;
  const out = new Float64Array(3 * pos.count);
  const top = { j: new Uint16Array(4 * pos.count), w: new Float32Array(4 * pos.count) };
  let unweighted = 0;
  for (let v = 0; v < pos.count; v++) {
    const x = pos.data[3 * v], y = pos.data[3 * v + 1], z = pos.data[3 * v + 2];
    let ox = 0, oy = 0, oz = 0, wsum = 0;
    for (const st of sets) {
      for (let k = 0; k < 4; k++) {
        const w = st.w.data[4 * v + k];
        if (w === 0) continue;
        const ji = st.j.data[4 * v + k];
        if (ji >= nj) rd.fail(`${what}: vertex ${v} uses joint ${ji}, but the skin has ${nj}`);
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
  return { positions: out, top, unweighted };
}

/** A primitive's triangles (lists, strips, fans), its indices offset by `base`. */
function primitiveTriangles(rd: GltfAccessors, prim: GPrimitive, mode: number, count: number, base: number, what: string): Uint32Array {
  let idx: Float64Array;
  if (prim.indices !== undefined) {
    const a = rd.accessor(prim.indices, `${what} indices`);
    const ctype = rd.doc.accessors![prim.indices].componentType;
    if (a.ncomp !== 1 || !(ctype === 5121 || ctype === 5123 || ctype === 5125)) rd.fail(`${what}: indices must be unsigned integer scalars`);
    idx = a.data;
  } else {
    idx = new Float64Array(count);
    for (let i = 0; i < count; i++) idx[i] = i;
  }
  for (let i = 0; i < idx.length; i++) if (idx[i] >= count) rd.fail(`${what}: index ${idx[i]} is out of range (${count} vertices)`);
  return triangleList(idx, mode, base);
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