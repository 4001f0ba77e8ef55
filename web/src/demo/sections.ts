// Horizontal cross-sections of a triangle mesh, and the convex outline of a chosen part of
// one: what the demo dress is drafted from (a tailor measures girths on horizontal planes).
// Plain typed arrays, no three.js, so that it runs in Node and in the browser.

/** One connected piece of a section: its points in the plane, x then z, interleaved. */
export interface SectionPiece {
  points: Float64Array; // x0, z0, x1, z1, ...
  cx: number; // centroid of the points
  cz: number;
  minX: number;
  maxX: number;
}

/** Triangles grouped by height so that a section visits only those that can cross it. */
export interface SectionIndex {
  positions: Float64Array;
  indices: Uint32Array;
  minY: number;
  maxY: number;
  bucketHeight: number;
  buckets: Uint32Array[]; // triangle ids whose y-range overlaps bucket k
}

export function buildSectionIndex(
  positions: Float64Array,
  indices: Uint32Array,
  bucketCount = 256,
): SectionIndex {
  let minY = Infinity;
  let maxY = -Infinity;
  for (let i = 1; i < positions.length; i += 3) {
    minY = Math.min(minY, positions[i]);
    maxY = Math.max(maxY, positions[i]);
  }
  const bucketHeight = Math.max((maxY - minY) / bucketCount, 1e-9);
  const lists: number[][] = Array.from({ length: bucketCount }, () => []);
  const triCount = indices.length / 3;
  for (let t = 0; t < triCount; t++) {
    const y0 = positions[3 * indices[3 * t] + 1];
    const y1 = positions[3 * indices[3 * t + 1] + 1];
    const y2 = positions[3 * indices[3 * t + 2] + 1];
    const lo = Math.max(0, Math.floor((Math.min(y0, y1, y2) - minY) / bucketHeight));
    const hi = Math.min(bucketCount - 1, Math.floor((Math.max(y0, y1, y2) - minY) / bucketHeight));
    for (let k = lo; k <= hi; k++) lists[k].push(t);
  }
  return {
    positions,
    indices,
    minY,
    maxY,
    bucketHeight,
    buckets: lists.map((l) => Uint32Array.from(l)),
  };
}

/**
 * The section of the mesh by the plane at height y, split into connected pieces.
 * A vertex counts as above the plane when its y >= the plane's, so every triangle crosses
 * with exactly 0 or 2 edges; pieces are joined through shared crossing edges (a closed
 * surface gives closed loops; a triangle soup still gives sensible pieces).
 */
export function sectionAt(index: SectionIndex, y: number): SectionPiece[] {
  const k = Math.floor((y - index.minY) / index.bucketHeight);
  if (k < 0 || k >= index.buckets.length) return [];
  const { positions: p, indices: ix } = index;
  const n = p.length / 3;
  const edgeId = new Map<number, number>(); // crossing edge (lo * n + hi) -> point id
  const px: number[] = [];
  const pz: number[] = [];
  const parent: number[] = [];
  const find = (a: number): number => {
    while (parent[a] !== a) {
      parent[a] = parent[parent[a]];
      a = parent[a];
    }
    return a;
  };
  const pointOf = (a: number, b: number): number => {
    const key = a < b ? a * n + b : b * n + a;
    let id = edgeId.get(key);
    if (id === undefined) {
      const ya = p[3 * a + 1];
      const yb = p[3 * b + 1];
      const t = (y - ya) / (yb - ya);
      id = px.length;
      px.push(p[3 * a] + t * (p[3 * b] - p[3 * a]));
      pz.push(p[3 * a + 2] + t * (p[3 * b + 2] - p[3 * a + 2]));
      parent.push(id);
      edgeId.set(key, id);
    }
    return id;
  };
  for (const t of index.buckets[k]) {
    const i0 = ix[3 * t];
    const i1 = ix[3 * t + 1];
    const i2 = ix[3 * t + 2];
    const a0 = p[3 * i0 + 1] >= y;
    const a1 = p[3 * i1 + 1] >= y;
    const a2 = p[3 * i2 + 1] >= y;
    if (a0 === a1 && a1 === a2) continue;
    // exactly two edges cross: the two that touch the vertex alone on its side
    const [lone, u, w] = a0 === a1 ? [i2, i0, i1] : a0 === a2 ? [i1, i2, i0] : [i0, i1, i2];
    const ra = find(pointOf(lone, u));
    const rb = find(pointOf(lone, w));
    if (ra !== rb) parent[ra] = rb;
  }
  const groups = new Map<number, number[]>();
  for (let i = 0; i < px.length; i++) {
    const r = find(i);
    let g = groups.get(r);
    if (!g) groups.set(r, (g = []));
    g.push(i);
  }
  const pieces: SectionPiece[] = [];
  for (const ids of groups.values()) {
    const points = new Float64Array(2 * ids.length);
    let cx = 0;
    let cz = 0;
    let minX = Infinity;
    let maxX = -Infinity;
    ids.forEach((id, i) => {
      points[2 * i] = px[id];
      points[2 * i + 1] = pz[id];
      cx += px[id];
      cz += pz[id];
      minX = Math.min(minX, px[id]);
      maxX = Math.max(maxX, px[id]);
    });
    pieces.push({ points, cx: cx / ids.length, cz: cz / ids.length, minX, maxX });
  }
  // Largest first, then by position: a deterministic order whatever the map did.
  pieces.sort((a, b) => b.points.length - a.points.length || a.cx - b.cx || a.cz - b.cz);
  return pieces;
}

/** Convex hull (Andrew's monotone chain), counter-clockwise in (x, z), as x, z pairs. */
export function convexHull(points: Float64Array): Float64Array {
  const n = points.length / 2;
  const order = Array.from({ length: n }, (_, i) => i);
  order.sort((a, b) => points[2 * a] - points[2 * b] || points[2 * a + 1] - points[2 * b + 1]);
  const cross = (o: number, a: number, b: number) =>
    (points[2 * a] - points[2 * o]) * (points[2 * b + 1] - points[2 * o + 1]) -
    (points[2 * a + 1] - points[2 * o + 1]) * (points[2 * b] - points[2 * o]);
  const hull: number[] = [];
  for (const pass of [order, [...order].reverse()]) {
    const start = hull.length;
    for (const i of pass) {
      while (hull.length >= start + 2 && cross(hull[hull.length - 2], hull[hull.length - 1], i) <= 0) {
        hull.pop();
      }
      hull.push(i);
    }
    hull.pop(); // the last point of one chain is the first of the next
  }
  const out = new Float64Array(2 * hull.length);
  hull.forEach((i, k) => {
    out[2 * k] = points[2 * i];
    out[2 * k + 1] = points[2 * i + 1];
  });
  return out;
}

/** Whether (x, z) lies inside a counter-clockwise convex polygon (x, z pairs). */
export function insideConvex(hull: Float64Array, x: number, z: number): boolean {
  const n = hull.length / 2;
  if (n < 3) return false;
  for (let i = 0; i < n; i++) {
    const j = (i + 1) % n;
    const c =
      (hull[2 * j] - hull[2 * i]) * (z - hull[2 * i + 1]) -
      (hull[2 * j + 1] - hull[2 * i + 1]) * (x - hull[2 * i]);
    if (c < 0) return false;
  }
  return true;
}

/**
 * Distance from (cx, cz) to the boundary of a convex polygon along direction (dx, dz), the
 * centre being inside it; 0 when the ray meets no edge (a degenerate polygon).
 */
export function rayExit(hull: Float64Array, cx: number, cz: number, dx: number, dz: number): number {
  const n = hull.length / 2;
  let best = 0;
  for (let i = 0; i < n; i++) {
    const j = (i + 1) % n;
    const ex = hull[2 * j] - hull[2 * i];
    const ez = hull[2 * j + 1] - hull[2 * i + 1];
    const denom = dx * ez - dz * ex;
    if (Math.abs(denom) < 1e-15) continue;
    const wx = hull[2 * i] - cx;
    const wz = hull[2 * i + 1] - cz;
    const t = (wx * ez - wz * ex) / denom; // along the ray
    const s = (wx * dz - wz * dx) / denom; // along the edge
    if (t > 0 && s >= -1e-9 && s <= 1 + 1e-9) best = Math.max(best, t);
  }
  return best;
}
