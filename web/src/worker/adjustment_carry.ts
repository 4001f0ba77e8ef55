// The last adjustment carried onto a new alignment, for a joint-drag preview: the adjustment
// (§5) moved each vertex of the aligned garment by a small offset (out of the body, onto it).
// A dragged joint re-aligns the garment exactly (§4, the core's align stage alone); the preview
// then adds each vertex's old offset, kept in the vertex's own frame (its normal and the edge to
// one neighbour) and turned as that frame turned, in place of the adjustment itself: exact for
// the parts the drag moves rigidly. The complete fit replaces it when the drag pauses or ends.
import { vertexNormals } from '../io/normals';

export class AdjustmentCarry {
  /** adjusted - aligned of the last complete fit, in each vertex's frame (t, b, n) then. */
  private local: Float64Array | null = null;
  /** Per vertex, another vertex of one of its triangles (-1: none): the frame's tangent. */
  private neighbour: Int32Array = new Int32Array(0);

  constructor(private indices: Uint32Array = new Uint32Array(0)) {}

  /** Whether a complete fit is remembered (else carry() returns the alignment unchanged). */
  get ready(): boolean {
    return this.local !== null;
  }

  /** New garment or body: no adjustment of theirs is known. */
  clear(indices?: Uint32Array): void {
    if (indices) this.indices = indices;
    this.local = null;
  }

  /** A complete fit: `aligned` is what the align stage gave, `adjusted` the fit. */
  remember(aligned: Float64Array, adjusted: Float64Array): void {
    if (aligned.length !== adjusted.length) throw new Error(`aligned (${aligned.length / 3}) and adjusted (${adjusted.length / 3}) garments differ in size`);
    const frames = this.frames(aligned);
    const local = new Float64Array(aligned.length);
    for (let v = 0; v < local.length; v += 3) {
      const x = adjusted[v] - aligned[v], y = adjusted[v + 1] - aligned[v + 1], z = adjusted[v + 2] - aligned[v + 2];
      for (let k = 0; k < 3; k++) local[v + k] = x * frames[3 * v + 3 * k] + y * frames[3 * v + 3 * k + 1] + z * frames[3 * v + 3 * k + 2];
    }
    this.local = local;
  }

  /** A new alignment with the remembered adjustment carried onto it. */
  carry(aligned: Float64Array): Float64Array {
    const out = Float64Array.from(aligned);
    const local = this.local;
    if (!local || local.length !== aligned.length) return out;
    const frames = this.frames(aligned);
    for (let v = 0; v < out.length; v += 3)
      for (let k = 0; k < 3; k++) {
        const axis = 3 * v + 3 * k;
        out[v] += local[v + k] * frames[axis];
        out[v + 1] += local[v + k] * frames[axis + 1];
        out[v + 2] += local[v + k] * frames[axis + 2];
      }
    return out;
  }

  // Per vertex, 9 numbers: the unit tangent t (to the neighbour, off the normal), b = n x t,
  // and the normal n. A vertex with no usable tangent gets the world axes.
  private frames(p: Float64Array): Float64Array {
    const n = p.length / 3;
    if (this.neighbour.length !== n) this.neighbour = neighbours(this.indices, n);
    const normals = vertexNormals({ positions: p, indices: this.indices });
    const f = new Float64Array(9 * n);
    for (let v = 0; v < n; v++) {
      const nx = normals[3 * v], ny = normals[3 * v + 1], nz = normals[3 * v + 2];
      const w = this.neighbour[v];
      let tx = 0, ty = 0, tz = 0;
      if (w >= 0) {
        tx = p[3 * w] - p[3 * v];
        ty = p[3 * w + 1] - p[3 * v + 1];
        tz = p[3 * w + 2] - p[3 * v + 2];
        const d = tx * nx + ty * ny + tz * nz;
        tx -= d * nx;
        ty -= d * ny;
        tz -= d * nz;
      }
      const len = Math.hypot(tx, ty, tz);
      if (!(len > 1e-12)) {
        f.set([1, 0, 0, 0, 1, 0, 0, 0, 1], 9 * v);
        continue;
      }
      tx /= len;
      ty /= len;
      tz /= len;
      f.set([tx, ty, tz, ny * tz - nz * ty, nz * tx - nx * tz, nx * ty - ny * tx, nx, ny, nz], 9 * v);
    }
    return f;
  }
}

function neighbours(indices: Uint32Array, n: number): Int32Array {
  const out = new Int32Array(n).fill(-1);
  for (let t = 0; t + 2 < indices.length; t += 3)
    for (let k = 0; k < 3; k++) if (out[indices[t + k]] < 0) out[indices[t + k]] = indices[t + ((k + 1) % 3)];
  return out;
}
