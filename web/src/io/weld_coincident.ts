// A mesh split at its UV seams (a glTF splits a vertex wherever its UVs or normals differ) has
// cracks for an inside test and a BVH. Exactly coincident vertices are one vertex of the
// surface: merged here, so a body read from such a file is closed again.
import type { MeshData } from './types';

/** For each vertex the first vertex at exactly the same place, or undefined when none repeats. */
export function coincidentVertices(positions: Float64Array): Uint32Array | undefined {
  const n = positions.length / 3;
  const first = new Map<string, number>();
  const to = new Uint32Array(n);
  let repeats = 0;
  for (let i = 0; i < n; i++) {
    const key = `${positions[3 * i]},${positions[3 * i + 1]},${positions[3 * i + 2]}`;
    const f = first.get(key);
    if (f === undefined) { first.set(key, i); to[i] = i; } else { to[i] = f; repeats++; }
  }
  return repeats ? to : undefined;
}

/**
 * Keeps the first of each group of coincident vertices (`to` from coincidentVertices): the
 * mesh's positions and faces, and any per-vertex arrays given with their stride.
 * Returns the new index of every input vertex too.
 */
export function mergeVertices(mesh: MeshData, to: Uint32Array, perVertex: { data: ArrayLike<number>; stride: number }[] = []):
  { mesh: MeshData; perVertex: Float64Array[]; index: Uint32Array } {
  const n = to.length;
  const index = new Uint32Array(n);
  let k = 0;
  for (let i = 0; i < n; i++) index[i] = to[i] === i ? k++ : index[to[i]];
  const positions = new Float64Array(3 * k);
  const arrays = perVertex.map((a) => new Float64Array(a.stride * k));
  for (let i = 0; i < n; i++) {
    if (to[i] !== i) continue;
    positions.set(mesh.positions.subarray(3 * i, 3 * i + 3), 3 * index[i]);
    perVertex.forEach((a, j) => { for (let c = 0; c < a.stride; c++) arrays[j][a.stride * index[i] + c] = a.data[a.stride * i + c]; });
  }
  const indices = mesh.indices.map((v) => index[v]);
  return { mesh: { positions, indices, ...(mesh.pieces && { pieces: mesh.pieces }) }, perVertex: arrays, index };
}
