// Vertex normals of a triangle mesh.
import type { MeshData } from './types';

/** Area-weighted vertex normals (unit length; +Y for vertices no face uses). */
export function vertexNormals(mesh: MeshData): Float32Array {
  const p = mesh.positions, ix = mesh.indices;
  const n = p.length / 3;
  const acc = new Float64Array(3 * n);
  for (let t = 0; t < ix.length; t += 3) {
    const a = 3 * ix[t], b = 3 * ix[t + 1], c = 3 * ix[t + 2];
    const ux = p[b] - p[a], uy = p[b + 1] - p[a + 1], uz = p[b + 2] - p[a + 2];
    const vx = p[c] - p[a], vy = p[c + 1] - p[a + 1], vz = p[c + 2] - p[a + 2];
    const cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    for (const q of [a, b, c]) { acc[q] += cx; acc[q + 1] += cy; acc[q + 2] += cz; }
  }
  const out = new Float32Array(3 * n);
  for (let i = 0; i < n; i++) {
    const x = acc[3 * i], y = acc[3 * i + 1], z = acc[3 * i + 2];
    const len = Math.hypot(x, y, z);
    if (len > 0 && Number.isFinite(len)) { out[3 * i] = x / len; out[3 * i + 1] = y / len; out[3 * i + 2] = z / len; }
    else out[3 * i + 1] = 1;
  }
  return out;
}
