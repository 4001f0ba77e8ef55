// GLB writing: one triangle mesh, optionally skinned, hand-written to stay small in the browser
// bundle (the made bodies and the tests use it; a fitted garment is written by
// garment_document.ts with its look).
import type { MeshData, SkeletonData } from './types';
import { fromTRS, identity, invertAffine, isIdentity, multiply, type Mat4 } from './mat4';
import { vertexNormals } from './normals';
import { CHUNK_BIN, CHUNK_JSON, GLB_MAGIC } from './gltf_container';
import type { GltfRig } from './gltf_skin';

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
