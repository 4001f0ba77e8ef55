// Measurements of a made body as a tape measures them (ISO 8559-1), on the body at rest
// (MakeHuman's A pose), metres. A girth is the perimeter of the convex hull of the body's
// section by a plane at the landmark (a tape spans the hollows): bust at the bust points,
// underbust under the breasts, waist the narrowest trunk section between the crotch and the
// underbust (natural waist, between the lower ribs and the hip bones), hips the widest over the
// buttocks, neck perpendicular to the neck between its base and middle, thigh just below the
// crotch, upper arm perpendicular to the arm midway from shoulder to elbow. Weight = volume x
// BODY_DENSITY_KG_M3.
import type { BodyModel, BodyShape } from './model';

/** Whole-body density used to turn volume into weight (kg/m^3; lungs at normal breathing). */
export const BODY_DENSITY_KG_M3 = 1010;

export const MEASUREMENT_KEYS = [
  'height', 'weight', 'bust', 'underbust', 'waist', 'hips', 'inseam', 'shoulder', 'arm', 'neck', 'thigh', 'upper_arm',
] as const;
export type MeasurementKey = typeof MEASUREMENT_KEYS[number];
/** Values in cm, weight in kg. */
export type Measurements = Record<MeasurementKey, number>;

/** The measured body's girths also as planes (for the size table: garment girth at the same place). */
export interface GirthPlane { point: [number, number, number]; normal: [number, number, number] }

const GIRTH_PLANES: MeasurementKey[] = ['bust', 'underbust', 'waist', 'hips', 'neck', 'thigh', 'upper_arm'];

/** Per-model precomputation: which edges each girth may cut. */
export interface MeasureSetup {
  trunkEdges: Uint32Array; // no arm vertex, no head
  neckEdges: Uint32Array;
  leftArmEdges: Uint32Array;
  leftLegEdges: Uint32Array;
  joint: Record<string, number>;
  /** vertices within 3 cm of the soles and of the crown on the base mesh. */
  soleVertices: Uint32Array;
  crownVertices: Uint32Array;
}

export function measureSetup(model: BodyModel): MeasureSetup {
  const joint: Record<string, number> = {};
  model.jointNames.forEach((n, i) => { joint[n] = i; });
  const nv = model.vertexCount;
  const dominant = (v: number) => model.jointNames[model.skinJoints[4 * v]];
  const isArm = new Uint8Array(nv), isNeck = new Uint8Array(nv), isUpperArmL = new Uint8Array(nv), isHead = new Uint8Array(nv), isLegL = new Uint8Array(nv);
  for (let v = 0; v < nv; v++) {
    const d = dominant(v);
    isArm[v] = /^(upperarm|lowerarm|wrist)/.test(d) ? 1 : 0;
    isNeck[v] = /^neck/.test(d) ? 1 : 0;
    isHead[v] = d === 'head' ? 1 : 0;
    isUpperArmL[v] = /^upperarm0[12]\.L$/.test(d) ? 1 : 0;
    isLegL[v] = /^(upperleg0[12]|pelvis)\.L$/.test(d) && model.base[3 * v] > 0 ? 1 : 0;
  }
  const pick = (keep: (a: number, b: number) => boolean) => {
    const out: number[] = [];
    for (let e = 0; e < model.edges.length; e += 2) {
      const a = model.edges[e], b = model.edges[e + 1];
      if (keep(a, b)) out.push(a, b);
    }
    return Uint32Array.from(out);
  };
  return {
    trunkEdges: pick((a, b) => !isArm[a] && !isArm[b] && !isHead[a] && !isHead[b]),
    neckEdges: pick((a, b) => isNeck[a] === 1 && isNeck[b] === 1),
    leftArmEdges: pick((a, b) => isUpperArmL[a] === 1 && isUpperArmL[b] === 1),
    leftLegEdges: pick((a, b) => isLegL[a] === 1 && isLegL[b] === 1),
    joint,
    ...extremes(model.base),
  };
}

function extremes(base: Float64Array): { soleVertices: Uint32Array; crownVertices: Uint32Array } {
  let lo = Infinity, hi = -Infinity;
  for (let i = 1; i < base.length; i += 3) { lo = Math.min(lo, base[i]); hi = Math.max(hi, base[i]); }
  const sole: number[] = [], crown: number[] = [];
  for (let v = 0; v < base.length / 3; v++) {
    if (base[3 * v + 1] < lo + 0.03) sole.push(v);
    if (base[3 * v + 1] > hi - 0.03) crown.push(v);
  }
  return { soleVertices: Uint32Array.from(sole), crownVertices: Uint32Array.from(crown) };
}

/**
 * What a full measurement found, reused to measure a slightly changed body quickly (the solver's
 * finite differences): the waist and hip levels (as fractions between crotch and underbust) and,
 * per girth, the edges near its plane.
 */
export interface MeasureCache {
  waistFraction: number;
  hipFraction: number;
  edges: Partial<Record<MeasurementKey, Uint32Array>>;
}

const scratch = { pts: new Float64Array(8192) };

/**
 * Convex hull perimeter of the section of `edges` by the plane (p, n), in the plane's 2D
 * coordinates (u, w); sideX > 0 keeps only points with x > 0. Returns 0 if fewer than 3 points.
 */
function sectionGirth(pos: Float64Array, edges: Uint32Array, p: ArrayLike<number>, n: ArrayLike<number>,
  near?: number[], band = 0): number {
  // basis of the plane
  let ux = 1, uy = 0, uz = 0;
  if (Math.abs(n[0]) > 0.9) { ux = 0; uy = 0; uz = 1; }
  // u = normalize(u - (u.n) n); w = n x u
  const d0 = ux * n[0] + uy * n[1] + uz * n[2];
  ux -= d0 * n[0]; uy -= d0 * n[1]; uz -= d0 * n[2];
  const ul = Math.hypot(ux, uy, uz); ux /= ul; uy /= ul; uz /= ul;
  const wx = n[1] * uz - n[2] * uy, wy = n[2] * ux - n[0] * uz, wz = n[0] * uy - n[1] * ux;
  let pts = scratch.pts;
  let np = 0;
  for (let e = 0; e < edges.length; e += 2) {
    const a = 3 * edges[e], b = 3 * edges[e + 1];
    const da = (pos[a] - p[0]) * n[0] + (pos[a + 1] - p[1]) * n[1] + (pos[a + 2] - p[2]) * n[2];
    const db = (pos[b] - p[0]) * n[0] + (pos[b + 1] - p[1]) * n[1] + (pos[b + 2] - p[2]) * n[2];
    if (near && Math.min(da, db) < band && Math.max(da, db) > -band) near.push(edges[e], edges[e + 1]);
    if ((da > 0) === (db > 0)) continue;
    const t = da / (da - db);
    const x = pos[a] + t * (pos[b] - pos[a]) - p[0], y = pos[a + 1] + t * (pos[b + 1] - pos[a + 1]) - p[1], z = pos[a + 2] + t * (pos[b + 2] - pos[a + 2]) - p[2];
    if (2 * np + 2 > pts.length) { const bigger = new Float64Array(pts.length * 2); bigger.set(pts); pts = scratch.pts = bigger; }
    pts[2 * np] = x * ux + y * uy + z * uz;
    pts[2 * np + 1] = x * wx + y * wy + z * wz;
    np++;
  }
  return hullPerimeter(pts, np);
}

/** Perimeter of the convex hull of n 2D points (xy interleaved); Andrew's monotone chain. */
let hullScratch = { keys: new Float64Array(1024), order: new Uint32Array(1024), hull: new Uint32Array(2050) };

export function hullPerimeter(pts: Float64Array, n: number): number {
  if (n < 3) return 0;
  // Sort by x with the native numeric sort: key = quantized x (0.1 um) * 2^14 + index.
  let minX = Infinity;
  for (let i = 0; i < n; i++) if (pts[2 * i] < minX) minX = pts[2 * i];
  if (hullScratch.keys.length < n) hullScratch = { keys: new Float64Array(2 * n), order: new Uint32Array(2 * n), hull: new Uint32Array(4 * n + 2) };
  const keys = hullScratch.keys.subarray(0, n), order = hullScratch.order, hull = hullScratch.hull;
  for (let i = 0; i < n; i++) keys[i] = Math.round((pts[2 * i] - minX) * 1e7) * 16384 + i;
  keys.sort();
  for (let i = 0; i < n; i++) order[i] = keys[i] % 16384;
  let k = 0;
  const cross = (o: number, a: number, b: number) =>
    (pts[2 * a] - pts[2 * o]) * (pts[2 * b + 1] - pts[2 * o + 1]) - (pts[2 * a + 1] - pts[2 * o + 1]) * (pts[2 * b] - pts[2 * o]);
  for (let i = 0; i < n; i++) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], order[i]) <= 0) k--;
    hull[k++] = order[i];
  }
  for (let i = n - 2, lower = k + 1; i >= 0; i--) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], order[i]) <= 0) k--;
    hull[k++] = order[i];
  }
  let per = 0;
  for (let i = 0; i + 1 < k; i++) per += Math.hypot(pts[2 * hull[i + 1]] - pts[2 * hull[i]], pts[2 * hull[i + 1] + 1] - pts[2 * hull[i] + 1]);
  return per;
}

const BIN_M = 0.01;

/** Edges binned by height (1 cm bins): an edge is in every bin its y range touches. */
interface EdgeBins { minY: number; start: Uint32Array; edges: Uint32Array }

function binEdges(pos: Float64Array, edges: Uint32Array): EdgeBins {
  let minY = Infinity, maxY = -Infinity;
  for (let e = 0; e < edges.length; e++) { const y = pos[3 * edges[e] + 1]; if (y < minY) minY = y; if (y > maxY) maxY = y; }
  const nb = Math.max(1, Math.ceil((maxY - minY) / BIN_M) + 1);
  const count = new Uint32Array(nb + 1);
  const lo = new Uint32Array(edges.length / 2), hi = new Uint32Array(edges.length / 2);
  for (let e = 0; e < edges.length / 2; e++) {
    const ya = pos[3 * edges[2 * e] + 1], yb = pos[3 * edges[2 * e + 1] + 1];
    lo[e] = Math.floor((Math.min(ya, yb) - minY) / BIN_M); hi[e] = Math.floor((Math.max(ya, yb) - minY) / BIN_M);
    for (let b = lo[e]; b <= hi[e]; b++) count[b + 1]++;
  }
  for (let b = 0; b < nb; b++) count[b + 1] += count[b];
  const out = new Uint32Array(2 * count[nb]);
  const fillAt = count.slice(0, nb);
  for (let e = 0; e < edges.length / 2; e++) {
    for (let b = lo[e]; b <= hi[e]; b++) { const at = fillAt[b]++; out[2 * at] = edges[2 * e]; out[2 * at + 1] = edges[2 * e + 1]; }
  }
  return { minY, start: count, edges: out };
}

/** The edges of the bin holding height y (those whose y range may contain y). */
function edgesAt(bins: EdgeBins, y: number): Uint32Array {
  const b = Math.floor((y - bins.minY) / BIN_M);
  if (b < 0 || b >= bins.start.length - 1) return new Uint32Array(0);
  return bins.edges.subarray(2 * bins.start[b], 2 * bins.start[b + 1]);
}

/** Volume enclosed by the body's triangles (m^3), about the body's centre to keep the error of
 * its small openings (eyes, mouth) low. */
export function bodyVolume(pos: Float64Array, tris: Uint32Array): number {
  let cx = 0, cy = 0, cz = 0;
  const nv = pos.length / 3;
  for (let i = 0; i < nv; i++) { cx += pos[3 * i]; cy += pos[3 * i + 1]; cz += pos[3 * i + 2]; }
  cx /= nv; cy /= nv; cz /= nv;
  let vol = 0;
  for (let t = 0; t < tris.length; t += 3) {
    const a = 3 * tris[t], b = 3 * tris[t + 1], c = 3 * tris[t + 2];
    const ax = pos[a] - cx, ay = pos[a + 1] - cy, az = pos[a + 2] - cz;
    const bx = pos[b] - cx, by = pos[b + 1] - cy, bz = pos[b + 2] - cz;
    const qx = pos[c] - cx, qy = pos[c + 1] - cy, qz = pos[c + 2] - cz;
    vol += ax * (by * qz - bz * qy) - ay * (bx * qz - bz * qx) + az * (bx * qy - by * qx);
  }
  return vol / 6;
}

const UP: [number, number, number] = [0, 1, 0];
const WAIST_RANGE = [0.4, 0.95], HIP_RANGE = [0.08, 0.5], SCAN_STEPS = 12;
const BAND_M = 0.03;

/**
 * Measures a body. Without `cache`: every measurement in full (the waist and hip scans), and
 * `fill`, when given, receives what a quick re-measurement needs. With `cache`: the same
 * landmarks, the waist and hips at the cached levels, only the edges near each plane.
 */
export function measureBody(model: BodyModel, setup: MeasureSetup, shape: BodyShape, which: Set<MeasurementKey>,
  cache?: MeasureCache, fill?: MeasureCache, planes?: Partial<Record<MeasurementKey, GirthPlane>>, scale = 1): Partial<Measurements> {
  // `scale`: the body is measured as if scaled by it (lengths x scale, weight x scale^3), and
  // heights are taken from its lowest point, so the solver needs neither scale nor floor it.
  const pos = shape.positions, J = shape.joints, L = model.landmarks;
  const head = (name: string) => { const j = setup.joint[name]; return [J[3 * j], J[3 * j + 1], J[3 * j + 2]]; };
  const vert = (v: number) => [pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]];
  const out: Partial<Measurements> = {};
  const cm = 100 * scale;
  const girth = (key: MeasurementKey, edgesOf: Uint32Array | (() => Uint32Array), p: number[], n: number[]) => {
    planes && (planes[key] = { point: [p[0], p[1], p[2]], normal: [n[0], n[1], n[2]] });
    const cached = cache?.edges[key];
    if (cached) return sectionGirth(pos, cached, p, n);
    const edges = typeof edgesOf === 'function' ? edgesOf() : edgesOf;
    if (fill) { const near: number[] = []; const g = sectionGirth(pos, edges, p, n, near, BAND_M); fill.edges[key] = Uint32Array.from(near); return g; }
    return sectionGirth(pos, edges, p, n);
  };
  let minY = Infinity, maxY = -Infinity;
  if (cache) {
    // a re-measurement: the lowest and highest points stay among the soles' and the crown's vertices
    for (const v of setup.soleVertices) if (pos[3 * v + 1] < minY) minY = pos[3 * v + 1];
    for (const v of setup.crownVertices) if (pos[3 * v + 1] > maxY) maxY = pos[3 * v + 1];
  } else {
    for (let i = 1; i < pos.length; i += 3) { const y = pos[i]; if (y < minY) minY = y; if (y > maxY) maxY = y; }
  }
  const heightM = maxY - minY;
  if (which.has('height')) out.height = heightM * cm;
  if (which.has('weight')) out.weight = bodyVolume(pos, model.triangles) * BODY_DENSITY_KG_M3 * scale * scale * scale;
  const crotchY = pos[3 * L.crotch + 1], underY = pos[3 * L.underbust_l + 1];
  let bins: EdgeBins | undefined;
  const trunkAt = (y: number) => { bins ??= binEdges(pos, setup.trunkEdges); return edgesAt(bins, y); };
  if (which.has('bust')) out.bust = girth('bust', () => trunkAt(pos[3 * L.bust_point_l + 1]), [0, pos[3 * L.bust_point_l + 1], 0], UP) * cm;
  if (which.has('underbust')) out.underbust = girth('underbust', () => trunkAt(underY), [0, underY, 0], UP) * cm;
  const scan = (key: MeasurementKey, range: number[], sign: number, cached: number | undefined): [number, number] => {
    const at = (f: number) => crotchY + f * (underY - crotchY);
    if (cached !== undefined) return [cached, girth(key, setup.trunkEdges, [0, at(cached), 0], UP)];
    let best = -Infinity, bestF = range[0];
    for (let s = 0; s <= SCAN_STEPS; s++) {
      const f = range[0] + (range[1] - range[0]) * (s / SCAN_STEPS);
      const g = sectionGirth(pos, trunkAt(at(f)), [0, at(f), 0], UP);
      if (sign * g > best) { best = sign * g; bestF = f; }
    }
    // refine around the best step, halving the step each round
    let h = (range[1] - range[0]) / SCAN_STEPS;
    for (let it = 0; it < 4; it++) {
      h /= 2;
      const f0 = bestF;
      for (const f of [f0 - h, f0 + h]) {
        if (f < range[0] || f > range[1]) continue;
        const g = sectionGirth(pos, trunkAt(at(f)), [0, at(f), 0], UP);
        if (sign * g > best) { best = sign * g; bestF = f; }
      }
    }
    return [bestF, girth(key, () => trunkAt(at(bestF)), [0, at(bestF), 0], UP)];
  };
  if (which.has('waist')) {
    const [f, g] = scan('waist', WAIST_RANGE, -1, cache?.waistFraction);
    if (fill) fill.waistFraction = f;
    out.waist = g * cm;
  }
  if (which.has('hips')) {
    const [f, g] = scan('hips', HIP_RANGE, 1, cache?.hipFraction);
    if (fill) fill.hipFraction = f;
    out.hips = g * cm;
  }
  if (which.has('inseam')) out.inseam = (crotchY - minY) * cm;
  const acrL = vert(L.acromion_l), acrR = vert(L.acromion_r);
  if (which.has('shoulder')) out.shoulder = Math.hypot(acrL[0] - acrR[0], acrL[1] - acrR[1], acrL[2] - acrR[2]) * cm;
  if (which.has('arm')) {
    const elbow = head('lowerarm01.L'), wrist = head('wrist.L');
    out.arm = (Math.hypot(acrL[0] - elbow[0], acrL[1] - elbow[1], acrL[2] - elbow[2]) +
      Math.hypot(elbow[0] - wrist[0], elbow[1] - wrist[1], elbow[2] - wrist[2])) * cm;
  }
  if (which.has('neck')) {
    const a = head('neck01'), b = head('neck02'), c = head('neck03');
    const n = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    const l = Math.hypot(n[0], n[1], n[2]);
    out.neck = girth('neck', setup.neckEdges, [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2], [n[0] / l, n[1] / l, n[2] / l]) * cm;
  }
  if (which.has('thigh')) {
    const h = heightM;
    out.thigh = girth('thigh', setup.leftLegEdges, [0, crotchY - 0.015 * h / 1.7, 0], UP) * cm;
  }
  if (which.has('upper_arm')) {
    const a = head('upperarm01.L'), b = head('lowerarm01.L');
    const n = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    const l = Math.hypot(n[0], n[1], n[2]);
    out.upper_arm = girth('upper_arm', setup.leftArmEdges, [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2], [n[0] / l, n[1] / l, n[2] / l]) * cm;
  }
  return out;
}

export { GIRTH_PLANES };
