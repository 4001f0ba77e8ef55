// Signed distance from garment vertices to the body, for the heat map only (the core's metrics
// are the reference). A uniform grid over the body's triangles, searched ring by ring up to a
// cap: beyond the cap a vertex is simply "far" (loose ease), so queries stay bounded.
// The sign comes from the vertex normals interpolated at the closest point: cheap, and right
// wherever the garment is close enough for the colour to matter.

import { vertexNormals } from '../io/gltf';

// Cell size in mean body edges: measured on a 13k-vertex body, 3.5k garment vertices.
const CELL_EDGES = 2;

export class BodyDistanceField {
  private readonly cell: number;
  private readonly origin: [number, number, number];
  private readonly dims: [number, number, number];
  private readonly cellStart: Uint32Array;
  private readonly cellTriangles: Uint32Array;
  private readonly normals: Float32Array;
  /** Per triangle: min xyz, max xyz, for a cheap reject before the exact closest point. */
  private readonly boxes: Float32Array;
  private readonly stamp: Uint32Array;
  private stampValue = 0;

  constructor(
    private readonly positions: Float64Array,
    private readonly indices: Uint32Array,
    readonly cap_m = 0.05,
  ) {
    const n = positions.length / 3, m = indices.length / 3;
    let x0 = Infinity, y0 = Infinity, z0 = Infinity, x1 = -Infinity, y1 = -Infinity, z1 = -Infinity;
    for (let i = 0; i < n; i++) {
      const x = positions[3 * i], y = positions[3 * i + 1], z = positions[3 * i + 2];
      x0 = Math.min(x0, x); y0 = Math.min(y0, y); z0 = Math.min(z0, z);
      x1 = Math.max(x1, x); y1 = Math.max(y1, y); z1 = Math.max(z1, z);
    }
    // About 2 triangles per cell along a surface: cell ~ 2 x mean edge, at least 1 cm.
    let edge = 0;
    for (let t = 0; t < m; t++) {
      const a = 3 * indices[3 * t], b = 3 * indices[3 * t + 1];
      edge += Math.hypot(positions[a] - positions[b], positions[a + 1] - positions[b + 1], positions[a + 2] - positions[b + 2]);
    }
    edge /= Math.max(m, 1);
    this.cell = Math.max(CELL_EDGES * edge, 0.005, Math.cbrt(((x1 - x0 + 1e-6) * (y1 - y0 + 1e-6) * (z1 - z0 + 1e-6)) / 2e6));
    this.origin = [x0 - this.cell, y0 - this.cell, z0 - this.cell];
    this.dims = [
      Math.ceil((x1 - x0) / this.cell) + 3,
      Math.ceil((y1 - y0) / this.cell) + 3,
      Math.ceil((z1 - z0) / this.cell) + 3,
    ];
    const cells = this.dims[0] * this.dims[1] * this.dims[2];
    // Two passes (count, fill): a compact CSR layout, no per-cell arrays.
    const counts = new Uint32Array(cells + 1);
    this.forTriangleCells(m, (c) => counts[c + 1]++);
    for (let c = 0; c < cells; c++) counts[c + 1] += counts[c];
    this.cellStart = counts;
    this.cellTriangles = new Uint32Array(counts[cells]);
    const fill = counts.slice(0, cells);
    this.forTriangleCells(m, (c, t) => (this.cellTriangles[fill[c]++] = t));
    this.normals = vertexNormals({ positions, indices });
    this.boxes = new Float32Array(6 * m);
    for (let t = 0; t < m; t++) {
      const a = 3 * indices[3 * t], b = 3 * indices[3 * t + 1], c = 3 * indices[3 * t + 2];
      for (let k = 0; k < 3; k++) {
        this.boxes[6 * t + k] = Math.min(positions[a + k], positions[b + k], positions[c + k]);
        this.boxes[6 * t + 3 + k] = Math.max(positions[a + k], positions[b + k], positions[c + k]);
      }
    }
    this.stamp = new Uint32Array(m);
  }

  /** Signed distances (m) of points to the body, clamped to ±cap_m (far = +cap_m). */
  signedDistances(points: Float64Array, out = new Float32Array(points.length / 3)): Float32Array {
    const q = new Float64Array(4);
    for (let i = 0; i < out.length; i++) out[i] = this.signedDistance(points[3 * i], points[3 * i + 1], points[3 * i + 2], q);
    return out;
  }

  private signedDistance(px: number, py: number, pz: number, q: Float64Array): number {
    const h = this.cell, [ox, oy, oz] = this.origin, [nx, ny, nz] = this.dims;
    const ci = Math.floor((px - ox) / h), cj = Math.floor((py - oy) / h), ck = Math.floor((pz - oz) / h);
    const maxRing = Math.ceil(this.cap_m / h) + 1;
    // Distance from p to the faces of its own cell: ring r lies at least (r - 1) h + edge away.
    const fx = (px - ox) / h - ci, fy = (py - oy) / h - cj, fz = (pz - oz) / h - ck;
    const edge = h * Math.min(fx, 1 - fx, fy, 1 - fy, fz, 1 - fz);
    const cap2 = this.cap_m * this.cap_m;
    let best = cap2, bestT = -1, bu = 0, bv = 0, bw = 0;
    const B = this.boxes;
    if (++this.stampValue === 0xffffffff) { this.stamp.fill(0); this.stampValue = 1; }
    const s = this.stampValue;
    for (let r = 0; r <= maxRing; r++) {
      // Every point of ring r is at least (r - 1) h + edge away: stop once the best is closer.
      if (r > 0) {
        const lower = (r - 1) * h + edge;
        if (lower * lower >= best) break;
      }
      for (let i = ci - r; i <= ci + r; i++) {
        if (i < 0 || i >= nx) continue;
        for (let j = cj - r; j <= cj + r; j++) {
          if (j < 0 || j >= ny) continue;
          for (let k = ck - r; k <= ck + r; k++) {
            if (k < 0 || k >= nz) continue;
            if (Math.max(Math.abs(i - ci), Math.abs(j - cj), Math.abs(k - ck)) !== r) continue;
            const c = (i * ny + j) * nz + k;
            for (let e = this.cellStart[c]; e < this.cellStart[c + 1]; e++) {
              const t = this.cellTriangles[e];
              if (this.stamp[t] === s) continue;
              this.stamp[t] = s;
              const ex = Math.max(B[6 * t] - px, 0, px - B[6 * t + 3]);
              const ey = Math.max(B[6 * t + 1] - py, 0, py - B[6 * t + 4]);
              const ez = Math.max(B[6 * t + 2] - pz, 0, pz - B[6 * t + 5]);
              if (ex * ex + ey * ey + ez * ez >= best) continue;
              const d2 = this.closestOnTriangle(t, px, py, pz, q);
              if (d2 < best) { best = d2; bestT = t; bu = q[1]; bv = q[2]; bw = q[3]; }
            }
          }
        }
      }
    }
    const d = Math.sqrt(best);
    if (bestT < 0 || d >= this.cap_m) return this.cap_m;
    const I = this.indices, N = this.normals, a = 3 * I[3 * bestT], b = 3 * I[3 * bestT + 1], c = 3 * I[3 * bestT + 2];
    const P = this.positions;
    const cx = bu * P[a] + bv * P[b] + bw * P[c], cy = bu * P[a + 1] + bv * P[b + 1] + bw * P[c + 1], cz = bu * P[a + 2] + bv * P[b + 2] + bw * P[c + 2];
    const gx = bu * N[a] + bv * N[b] + bw * N[c], gy = bu * N[a + 1] + bv * N[b + 1] + bw * N[c + 1], gz = bu * N[a + 2] + bv * N[b + 2] + bw * N[c + 2];
    const side = (px - cx) * gx + (py - cy) * gy + (pz - cz) * gz;
    return side < 0 ? -d : d;
  }

  // Squared distance to triangle t; q[1..3] = barycentric weights of the closest point
  // (Ericson, Real-Time Collision Detection §5.1.5, region tests).
  private closestOnTriangle(t: number, px: number, py: number, pz: number, q: Float64Array): number {
    const P = this.positions, I = this.indices;
    const a = 3 * I[3 * t], b = 3 * I[3 * t + 1], c = 3 * I[3 * t + 2];
    const abx = P[b] - P[a], aby = P[b + 1] - P[a + 1], abz = P[b + 2] - P[a + 2];
    const acx = P[c] - P[a], acy = P[c + 1] - P[a + 1], acz = P[c + 2] - P[a + 2];
    const apx = px - P[a], apy = py - P[a + 1], apz = pz - P[a + 2];
    let u: number, v: number, w: number;
    const d1 = abx * apx + aby * apy + abz * apz, d2 = acx * apx + acy * apy + acz * apz;
    if (d1 <= 0 && d2 <= 0) { u = 1; v = 0; w = 0; } else {
      const bpx = px - P[b], bpy = py - P[b + 1], bpz = pz - P[b + 2];
      const d3 = abx * bpx + aby * bpy + abz * bpz, d4 = acx * bpx + acy * bpy + acz * bpz;
      if (d3 >= 0 && d4 <= d3) { u = 0; v = 1; w = 0; } else {
        const vc = d1 * d4 - d3 * d2;
        if (vc <= 0 && d1 >= 0 && d3 <= 0) { const s = d1 / (d1 - d3); u = 1 - s; v = s; w = 0; } else {
          const cpx = px - P[c], cpy = py - P[c + 1], cpz = pz - P[c + 2];
          const d5 = abx * cpx + aby * cpy + abz * cpz, d6 = acx * cpx + acy * cpy + acz * cpz;
          if (d6 >= 0 && d5 <= d6) { u = 0; v = 0; w = 1; } else {
            const vb = d5 * d2 - d1 * d6;
            if (vb <= 0 && d2 >= 0 && d6 <= 0) { const s = d2 / (d2 - d6); u = 1 - s; v = 0; w = s; } else {
              const va = d3 * d6 - d5 * d4;
              if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
                const s = (d4 - d3) / (d4 - d3 + (d5 - d6)); u = 0; v = 1 - s; w = s;
              } else {
                const den = 1 / (va + vb + vc); v = vb * den; w = vc * den; u = 1 - v - w;
              }
            }
          }
        }
      }
    }
    q[1] = u; q[2] = v; q[3] = w;
    const x = u * P[a] + v * P[b] + w * P[c] - px, y = u * P[a + 1] + v * P[b + 1] + w * P[c + 1] - py, z = u * P[a + 2] + v * P[b + 2] + w * P[c + 2] - pz;
    return x * x + y * y + z * z;
  }

  private forTriangleCells(m: number, f: (cell: number, t: number) => void): void {
    const P = this.positions, I = this.indices, h = this.cell, [ox, oy, oz] = this.origin, [, ny, nz] = this.dims;
    for (let t = 0; t < m; t++) {
      const a = 3 * I[3 * t], b = 3 * I[3 * t + 1], c = 3 * I[3 * t + 2];
      const i0 = Math.floor((Math.min(P[a], P[b], P[c]) - ox) / h), i1 = Math.floor((Math.max(P[a], P[b], P[c]) - ox) / h);
      const j0 = Math.floor((Math.min(P[a + 1], P[b + 1], P[c + 1]) - oy) / h), j1 = Math.floor((Math.max(P[a + 1], P[b + 1], P[c + 1]) - oy) / h);
      const k0 = Math.floor((Math.min(P[a + 2], P[b + 2], P[c + 2]) - oz) / h), k1 = Math.floor((Math.max(P[a + 2], P[b + 2], P[c + 2]) - oz) / h);
      for (let i = i0; i <= i1; i++) for (let j = j0; j <= j1; j++) for (let k = k0; k <= k1; k++) f((i * ny + j) * nz + k, t);
    }
  }
}
