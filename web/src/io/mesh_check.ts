// Sanity checks on an input mesh before it reaches the core: fatal problems throw InputError,
// the rest come back as one-line warnings the CLI or the app can show.
import { InputError, type MeshData } from './types';

/** The CLI and the app refuse meshes with more vertices than this (memory and time of a fit). */
export const MAX_VERTICES = 2_000_000;

/** Squared length of the bounding-box diagonal (0 for an empty or single-point mesh). */
export function bboxDiagonal2(positions: Float64Array): number {
  const n = positions.length / 3;
  if (n === 0) return 0;
  let x0 = Infinity, y0 = Infinity, z0 = Infinity, x1 = -Infinity, y1 = -Infinity, z1 = -Infinity;
  for (let i = 0; i < n; i++) {
    const x = positions[3 * i], y = positions[3 * i + 1], z = positions[3 * i + 2];
    if (x < x0) x0 = x; if (x > x1) x1 = x;
    if (y < y0) y0 = y; if (y > y1) y1 = y;
    if (z < z0) z0 = z; if (z > z1) z1 = z;
  }
  return (x1 - x0) ** 2 + (y1 - y0) ** 2 + (z1 - z0) ** 2;
}

/**
 * Number of zero-area triangles. "Zero" is relative to the mesh size (|cross| <= 1e-12 diag^2),
 * so that collinear float32 vertices count as degenerate in any unit. Indices must be in range.
 */
export function countDegenerateTriangles(positions: Float64Array, indices: Uint32Array): number {
  const tol = 1e-12 * bboxDiagonal2(positions);
  const tol2 = tol * tol;
  let count = 0;
  const m = indices.length / 3;
  for (let t = 0; t < m; t++) {
    const a = 3 * indices[3 * t], b = 3 * indices[3 * t + 1], c = 3 * indices[3 * t + 2];
    const ux = positions[b] - positions[a], uy = positions[b + 1] - positions[a + 1], uz = positions[b + 2] - positions[a + 2];
    const vx = positions[c] - positions[a], vy = positions[c + 1] - positions[a + 1], vz = positions[c + 2] - positions[a + 2];
    const cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    if (cx * cx + cy * cy + cz * cz <= tol2) count++;
  }
  return count;
}

export interface MeshCheckOptions {
  /** Vertex limit (default MAX_VERTICES). */
  maxVertices?: number;
}

export interface MeshCheckResult {
  /** One line each, meant for the user; empty when the mesh is clean. */
  warnings: string[];
  vertices: number;
  triangles: number;
  degenerateTriangles: number;
  /** Edges shared by more than two triangles. */
  nonManifoldEdges: number;
  /** Edges with exactly one triangle (open boundaries, normal for garments). */
  boundaryEdges: number;
  /** Manifold edges whose two triangles traverse them in the same direction (flipped faces). */
  inconsistentEdges: number;
  /** Vertices no triangle uses (kept: an OBJ garment keeps its vertex count). */
  unreferencedVertices: number;
}

/**
 * Checks a mesh: throws InputError for what makes it unusable (no vertices or faces, a
 * non-finite coordinate, an index out of range, only zero-area faces, too many vertices) and
 * returns warnings for what a fit survives (degenerate faces, non-manifold or flipped edges).
 * `what` names the mesh in messages, e.g. "garment tshirt.obj".
 */
export function checkMesh(mesh: MeshData, what: string, options: MeshCheckOptions = {}): MeshCheckResult {
  const maxVertices = options.maxVertices ?? MAX_VERTICES;
  const { positions, indices } = mesh;
  if (positions.length % 3 !== 0) throw new InputError(`${what}: the positions array length ${positions.length} is not a multiple of 3`);
  if (indices.length % 3 !== 0) throw new InputError(`${what}: the index array length ${indices.length} is not a multiple of 3 (triangles expected)`);
  const n = positions.length / 3;
  const m = indices.length / 3;
  if (n === 0) throw new InputError(`${what} has no vertices`);
  if (n > maxVertices) throw new InputError(`${what} has ${n} vertices, more than the limit of ${maxVertices}`);
  if (m === 0) throw new InputError(`${what} has no faces`);
  for (let i = 0; i < positions.length; i++) {
    if (!Number.isFinite(positions[i])) {
      throw new InputError(`${what}: vertex ${Math.floor(i / 3)} has a non-finite coordinate (${positions[i]})`);
    }
  }
  for (let i = 0; i < indices.length; i++) {
    if (indices[i] >= n) {
      throw new InputError(`${what}: triangle ${Math.floor(i / 3)} uses vertex ${indices[i]}, but there are only ${n} vertices`);
    }
  }
  const degenerate = countDegenerateTriangles(positions, indices);
  if (degenerate === m) throw new InputError(`${what}: all ${m} faces have zero area`);

  // Edge statistics by sorting keys (faster and leaner than a Map for millions of edges):
  // key = 2 * (lo * n + hi) + (direction bit), exact in a double for n <= 2^25.
  const keys = new Float64Array(3 * m);
  let k = 0;
  for (let t = 0; t < m; t++) {
    for (let e = 0; e < 3; e++) {
      const a = indices[3 * t + e], b = indices[3 * t + ((e + 1) % 3)];
      if (a === b) continue; // an edge of a collapsed face carries no topology
      keys[k++] = a < b ? 2 * (a * n + b) : 2 * (b * n + a) + 1;
    }
  }
  const sorted = keys.subarray(0, k).sort();
  let nonManifold = 0, boundary = 0, inconsistent = 0;
  for (let i = 0; i < k; ) {
    const edge = Math.floor(sorted[i] / 2);
    let j = i, forward = 0;
    while (j < k && Math.floor(sorted[j] / 2) === edge) {
      if (sorted[j] % 2 === 0) forward++;
      j++;
    }
    const count = j - i;
    if (count === 1) boundary++;
    else if (count > 2) nonManifold++;
    else if (forward !== 1) inconsistent++;
    i = j;
  }
  const used = new Uint8Array(n);
  for (let i = 0; i < indices.length; i++) used[indices[i]] = 1;
  let unreferenced = 0;
  for (let i = 0; i < n; i++) if (!used[i]) unreferenced++;

  const warnings: string[] = [];
  if (degenerate > 0) warnings.push(`${what}: ${degenerate} of ${m} faces have zero area`);
  if (nonManifold > 0) warnings.push(`${what}: ${nonManifold} edges are shared by more than two faces (non-manifold)`);
  if (inconsistent > 0) warnings.push(`${what}: ${inconsistent} edges join faces of opposite orientation (flipped faces)`);
  if (unreferenced > 0) warnings.push(`${what}: ${unreferenced} vertices are used by no face`);
  return {
    warnings, vertices: n, triangles: m, degenerateTriangles: degenerate,
    nonManifoldEdges: nonManifold, boundaryEdges: boundary, inconsistentEdges: inconsistent,
    unreferencedVertices: unreferenced,
  };
}

/**
 * The mesh without the faces a fit cannot use: zero-area faces (as countDegenerateTriangles
 * finds them) and repeats of a face (the same three vertices, either winding; the first is
 * kept). Vertices are kept as they are (an OBJ garment keeps its vertex order and count), so
 * the faces of an output file can stay those of its input. `notes` says what was removed.
 */
export function withoutUnusableFaces(mesh: MeshData, what: string): { mesh: MeshData; notes: string[] } {
  const { positions, indices } = mesh;
  const m = indices.length / 3;
  const tol = 1e-12 * bboxDiagonal2(positions);
  const tol2 = tol * tol;
  const seen = new Set<string>();
  const keep = new Uint8Array(m);
  let degenerate = 0, repeated = 0;
  for (let t = 0; t < m; t++) {
    const i0 = indices[3 * t], i1 = indices[3 * t + 1], i2 = indices[3 * t + 2];
    const a = 3 * i0, b = 3 * i1, c = 3 * i2;
    const ux = positions[b] - positions[a], uy = positions[b + 1] - positions[a + 1], uz = positions[b + 2] - positions[a + 2];
    const vx = positions[c] - positions[a], vy = positions[c + 1] - positions[a + 1], vz = positions[c + 2] - positions[a + 2];
    const cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    if (cx * cx + cy * cy + cz * cz <= tol2) { degenerate++; continue; }
    const s = [i0, i1, i2].sort((p, q) => p - q);
    const key = `${s[0]},${s[1]},${s[2]}`;
    if (seen.has(key)) { repeated++; continue; }
    seen.add(key);
    keep[t] = 1;
  }
  if (!degenerate && !repeated) return { mesh, notes: [] };
  const out = new Uint32Array(3 * (m - degenerate - repeated));
  let o = 0;
  // Pieces keep their runs of faces: count what is left of each.
  const pieces = mesh.pieces?.map((p) => {
    let left = 0;
    for (let t = p.firstTriangle; t < p.firstTriangle + p.triangleCount; t++) if (keep[t]) left++;
    return { ...p, triangleCount: left };
  });
  for (let t = 0; t < m; t++) if (keep[t]) { out.set(indices.subarray(3 * t, 3 * t + 3), o); o += 3; }
  if (pieces) { let first = 0; for (const p of pieces) { p.firstTriangle = first; first += p.triangleCount; } }
  const said: string[] = [];
  if (repeated) said.push(`${repeated} repeated face${repeated > 1 ? 's' : ''}`);
  if (degenerate) said.push(`${degenerate} zero-area face${degenerate > 1 ? 's' : ''}`);
  return {
    mesh: { positions, indices: out, ...(pieces && { pieces }) },
    notes: [`${what}: ${said.join(' and ')} left out of the fit (the output keeps them)`],
  };
}

/** The mesh with only the vertices its faces use, and which input vertex each one is. */
export function usedVertices(mesh: MeshData): { mesh: MeshData; used: Uint32Array } | undefined {
  const n = mesh.positions.length / 3;
  const slot = new Int32Array(n).fill(-1);
  let k = 0;
  for (const v of mesh.indices) if (slot[v] < 0) slot[v] = 0;
  for (let i = 0; i < n; i++) if (slot[i] === 0) slot[i] = k++;
  if (k === n) return undefined;
  const used = new Uint32Array(k), positions = new Float64Array(3 * k);
  for (let i = 0; i < n; i++) if (slot[i] >= 0) { used[slot[i]] = i; positions.set(mesh.positions.subarray(3 * i, 3 * i + 3), 3 * slot[i]); }
  return { mesh: { positions, indices: mesh.indices.map((v) => slot[v]), ...(mesh.pieces && { pieces: mesh.pieces }) }, used };
}

/**
 * Positions for all input vertices from those of the used ones: a vertex no face uses moves
 * as the nearest used vertex moved (it has nothing else to follow).
 */
export function withUnusedVertices(original: Float64Array, used: Uint32Array, fitted: Float64Array): Float64Array {
  const out = Float64Array.from(original);
  const isUsed = new Uint8Array(original.length / 3);
  used.forEach((v, i) => { isUsed[v] = 1; out.set(fitted.subarray(3 * i, 3 * i + 3), 3 * v); });
  for (let v = 0; v < isUsed.length; v++) {
    if (isUsed[v]) continue;
    let best = 0, bestD = Infinity;
    for (let i = 0; i < used.length; i++) {
      const u = 3 * used[i];
      const d = (original[u] - original[3 * v]) ** 2 + (original[u + 1] - original[3 * v + 1]) ** 2 + (original[u + 2] - original[3 * v + 2]) ** 2;
      if (d < bestD) { bestD = d; best = i; }
    }
    for (let c = 0; c < 3; c++) out[3 * v + c] = original[3 * v + c] + fitted[3 * best + c] - original[3 * used[best] + c];
  }
  return out;
}
