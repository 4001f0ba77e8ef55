// The demo garment: a strapless, sleeveless dress drafted on a given body (the demo's default
// body), from under the arms to above the knee, with a flared skirt and a ruffled
// (sinusoidal flounce) hem. It is the project's own procedural garment, so the demo needs no
// third-party garment asset.
//
// Drafting, as a tailor would from horizontal girths: at each ring height the body's section
// (torso above the crotch, both legs below it; arms and hands left out) is wrapped by its
// convex outline, as cloth bridges hollows; the ring is that outline pushed out by the ease.
// Below the widest hip girth the skirt no longer follows the legs: it hangs from the hip ring
// and widens by a flare angle. The bottom band adds the flounce, a radial sine wave that only
// ever pushes outwards, so no ring comes closer to the body than its ease.
// Plain typed arrays, no three.js: the same code runs in Node and in the browser.

import { InputError } from '../io/types';
import { buildSectionIndex, convexHull, insideConvex, rayExit, sectionAt, type SectionIndex, type SectionPiece } from './sections';

export interface DemoDressOptions {
  /** Vertices around each ring (default 96). */
  segments?: number;
  /** Rings from the top edge to the hem (default 36). */
  rings?: number;
  /** Gap between the body's convex outline and the dress, metres (default 0.015). */
  ease?: number;
  /** Height of the top edge (default: found under the armpits, clear of the arms). */
  topY?: number;
  /** Height of the hem (default: 36% of the stature above the soles, above the knee). */
  hemY?: number;
  /** Flare of the skirt below the hips, degrees from vertical (default 14). */
  flareDegrees?: number;
  /** Number of flounce waves around the hem (default 14). */
  ruffleWaves?: number;
  /** Peak outward swing of a flounce wave at the hem, metres (default 0.018). */
  ruffleAmplitude?: number;
  /** Height of the flounce band above the hem, metres (default 0.12). */
  ruffleDepth?: number;
}

export interface DemoDress {
  /** xyz per vertex, metres; vertex k * segments + j is ring k (0 = top), angle j. */
  positions: Float64Array;
  /** Counter-clockwise seen from outside. */
  indices: Uint32Array;
  info: {
    rings: number;
    segments: number;
    topY: number;
    hipY: number;
    hemY: number;
    ease: number;
  };
}

const MAX_TOP_STEPS = 60; // lowering the top edge until it clears the arms: at most 30 cm

/** The dress for `body` (metres, +Y up, facing +Z, standing: soles at its lowest point). */
export function makeDemoDress(
  body: { positions: Float64Array; indices: Uint32Array },
  options: DemoDressOptions = {},
): DemoDress {
  const { positions, indices } = body;
  checkBody(positions, indices);
  const segments = integerOption(options.segments, 96, 8, 4096, 'segments');
  const rings = integerOption(options.rings, 36, 3, 4096, 'rings');
  const ease = numberOption(options.ease, 0.015, 0, 0.5, 'ease');
  const flare = Math.tan((numberOption(options.flareDegrees, 14, 0, 60, 'flareDegrees') * Math.PI) / 180);
  const waves = integerOption(options.ruffleWaves, 14, 0, 1000, 'ruffleWaves');
  const amplitude = numberOption(options.ruffleAmplitude, 0.018, 0, 0.5, 'ruffleAmplitude');
  const ruffleDepth = numberOption(options.ruffleDepth, 0.12, 1e-3, 2, 'ruffleDepth');

  const index = buildSectionIndex(positions, indices);
  const stature = index.maxY - index.minY;
  if (!(stature > 0.3)) throw new InputError(`The body is ${stature.toFixed(3)} m tall: a standing body in metres is needed for the demo dress.`);
  let minX = Infinity;
  let maxX = -Infinity;
  for (let i = 0; i < positions.length; i += 3) {
    minX = Math.min(minX, positions[i]);
    maxX = Math.max(maxX, positions[i]);
  }
  const midX = 0.5 * (minX + maxX); // the body's sagittal plane (it is near symmetric)

  const hemY = numberOption(options.hemY, index.minY + 0.36 * stature, index.minY, index.maxY, 'hemY');
  const topY =
    options.topY !== undefined
      ? numberOption(options.topY, 0, hemY, index.maxY, 'topY')
      : findTopEdge(index, midX, stature, ease);
  if (!(topY - hemY > 0.05)) throw new InputError(`The dress's top edge (y = ${topY.toFixed(3)}) must be at least 5 cm above its hem (y = ${hemY.toFixed(3)}).`);

  // The section outlines, ring by ring from the top. Each ring also samples the planes half a
  // ring above and below, so that the body cannot bulge out between two rings.
  const ys = Array.from({ length: rings }, (_, k) => topY - ((topY - hemY) * k) / (rings - 1));
  const step = (topY - hemY) / (rings - 1);
  const hulls: Float64Array[] = [];
  let previous: Float64Array | null = null;
  for (let k = 0; k < rings; k++) {
    const planes = [ys[k]];
    if (k > 0) planes.push(ys[k] + 0.5 * step);
    if (k < rings - 1) planes.push(ys[k] - 0.5 * step);
    const kept: number[] = [];
    for (const y of planes) {
      for (const piece of keptPieces(sectionAt(index, y), previous, midX)) {
        for (const v of piece.points) kept.push(v);
      }
    }
    if (kept.length < 6) throw new InputError(`The body has no torso or leg section at y = ${ys[k].toFixed(3)} m, where the demo dress needs one.`);
    const hull = convexHull(Float64Array.from(kept));
    hulls.push(hull);
    previous = hull;
  }

  // Centres: the outline's box centre, smoothed over neighbouring rings; the skirt below the
  // hips hangs around the hip ring's centre.
  const boxCentres = hulls.map(boxCentre);
  const hip = widestRing(hulls, ys, index.minY + 0.4 * stature, index.minY + 0.58 * stature);
  const centres = boxCentres.map((c, k) => {
    if (k > hip) return boxCentres[hip];
    let sx = 0;
    let sz = 0;
    let n = 0;
    for (let i = Math.max(0, k - 2); i <= Math.min(hip, k + 2); i++, n++) {
      sx += boxCentres[i][0];
      sz += boxCentres[i][1];
    }
    const smooth: [number, number] = [sx / n, sz / n];
    return insideConvex(hulls[k], smooth[0], smooth[1]) ? smooth : c;
  });

  const cosA = new Float64Array(segments);
  const sinA = new Float64Array(segments);
  for (let j = 0; j < segments; j++) {
    const a = (2 * Math.PI * j) / segments; // 0 = front (+Z), then towards +X
    sinA[j] = Math.sin(a);
    cosA[j] = Math.cos(a);
  }
  const radiusOf = (k: number, j: number) => rayExit(hulls[k], centres[k][0], centres[k][1], sinA[j], cosA[j]);
  const hipRadius = Float64Array.from({ length: segments }, (_, j) => radiusOf(hip, j));

  const out = new Float64Array(3 * rings * segments);
  for (let k = 0; k < rings; k++) {
    const [cx, cz] = centres[k];
    const drop = Math.max(0, ys[hip] - ys[k]); // below the hip ring
    // Flounce weight: 0 at the top of the band, 1 at the hem, smooth in between.
    const u = Math.min(1, Math.max(0, (hemY + ruffleDepth - ys[k]) / ruffleDepth));
    const s = u * u * (3 - 2 * u);
    for (let j = 0; j < segments; j++) {
      const fitted = radiusOf(k, j) + ease;
      let r = fitted;
      if (k > hip) r = Math.max(fitted, hipRadius[j] + ease + drop * flare);
      r += amplitude * s * (1 + Math.sin(waves * ((2 * Math.PI * j) / segments)));
      const o = 3 * (k * segments + j);
      out[o] = cx + r * sinA[j];
      out[o + 1] = ys[k];
      out[o + 2] = cz + r * cosA[j];
    }
  }

  // Quads between rings k and k + 1, split into two counter-clockwise (outward) triangles.
  const tris = new Uint32Array(6 * (rings - 1) * segments);
  let t = 0;
  for (let k = 0; k + 1 < rings; k++) {
    for (let j = 0; j < segments; j++) {
      const a = k * segments + j;
      const b = k * segments + ((j + 1) % segments);
      const c = a + segments;
      const d = b + segments;
      tris.set([a, c, d, a, d, b], t);
      t += 6;
    }
  }
  return { positions: out, indices: tris, info: { rings, segments, topY, hipY: ys[hip], hemY, ease } };
}

/**
 * The pieces of a section that belong to the dress's part of the body. The first ring takes
 * the largest piece cut by the sagittal plane (the torso, not the arms); each next ring the
 * pieces whose centre lies inside the previous ring's outline, so the torso carries on into
 * both legs while arms and hands, which hang outside it, are left out.
 */
function keptPieces(pieces: SectionPiece[], previous: Float64Array | null, midX: number): SectionPiece[] {
  if (previous === null) {
    const torso = pieces.find((p) => p.minX <= midX && p.maxX >= midX);
    return torso ? [torso] : [];
  }
  return pieces.filter((p) => insideConvex(previous, p.cx, p.cz));
}

/**
 * The top edge: just under the armpits, lowered until the ring (outline plus ease, with 5 mm
 * to spare) keeps clear of the arms. The armpit is where, going up the chest, the piece
 * under the sagittal plane suddenly widens because the arms join it.
 */
function findTopEdge(index: SectionIndex, midX: number, stature: number, ease: number): number {
  const stepY = 0.005;
  const widthAt = (y: number) => {
    const torso = keptPieces(sectionAt(index, y), null, midX)[0];
    return torso ? torso.maxX - torso.minX : 0;
  };
  let armpit = index.minY + 0.74 * stature; // used if no arm ever joins (arms held away)
  let last = widthAt(index.minY + 0.6 * stature);
  for (let y = index.minY + 0.6 * stature + stepY; y < index.minY + 0.88 * stature; y += stepY) {
    const w = widthAt(y);
    if (w === 0) break; // above the torso (a gap before the head): no arm joined it
    if (last > 0 && w > last + 0.04) {
      armpit = y - stepY;
      break;
    }
    last = w;
  }
  let y = armpit - 0.02;
  for (let i = 0; i < MAX_TOP_STEPS && clashesWithArms(index, y, midX, ease + 0.005); i++) y -= stepY;
  return y;
}

/** Whether a ring at height y, the torso outline pushed out by `clearance`, reaches another piece. */
function clashesWithArms(index: SectionIndex, y: number, midX: number, clearance: number): boolean {
  const pieces = sectionAt(index, y);
  const torso = keptPieces(pieces, null, midX)[0];
  if (!torso) return false;
  const hull = convexHull(torso.points);
  const [cx, cz] = boxCentre(hull);
  for (const piece of pieces) {
    if (piece === torso) continue;
    for (let i = 0; i < piece.points.length; i += 2) {
      const dx = piece.points[i] - cx;
      const dz = piece.points[i + 1] - cz;
      const d = Math.hypot(dx, dz);
      if (d === 0 || d < rayExit(hull, cx, cz, dx / d, dz / d) + clearance) return true;
    }
  }
  return false;
}

/** Index of the ring whose outline has the largest perimeter among rings with y in [lo, hi]. */
function widestRing(hulls: Float64Array[], ys: number[], lo: number, hi: number): number {
  let best = -1;
  let bestGirth = -Infinity;
  hulls.forEach((h, k) => {
    if (ys[k] < lo || ys[k] > hi) return;
    let girth = 0;
    const n = h.length / 2;
    for (let i = 0; i < n; i++) {
      const j = (i + 1) % n;
      girth += Math.hypot(h[2 * j] - h[2 * i], h[2 * j + 1] - h[2 * i + 1]);
    }
    if (girth > bestGirth) {
      bestGirth = girth;
      best = k;
    }
  });
  // No ring in the hip band (a dress drafted high or low): hang the skirt from the last ring.
  return best >= 0 ? best : hulls.length - 1;
}

function boxCentre(hull: Float64Array): [number, number] {
  let x0 = Infinity;
  let x1 = -Infinity;
  let z0 = Infinity;
  let z1 = -Infinity;
  for (let i = 0; i < hull.length; i += 2) {
    x0 = Math.min(x0, hull[i]);
    x1 = Math.max(x1, hull[i]);
    z0 = Math.min(z0, hull[i + 1]);
    z1 = Math.max(z1, hull[i + 1]);
  }
  return [0.5 * (x0 + x1), 0.5 * (z0 + z1)];
}

function checkBody(positions: Float64Array, indices: Uint32Array): void {
  if (positions.length === 0 || positions.length % 3 !== 0) throw new InputError('The body needs xyz positions (a multiple of 3 numbers, at least one vertex).');
  if (indices.length === 0 || indices.length % 3 !== 0) throw new InputError('The body needs triangles (a multiple of 3 indices, at least one triangle).');
  for (let i = 0; i < positions.length; i++) {
    if (!Number.isFinite(positions[i])) throw new InputError(`The body's vertex ${Math.floor(i / 3)} has a coordinate that is not a finite number.`);
  }
  const n = positions.length / 3;
  for (let i = 0; i < indices.length; i++) {
    if (indices[i] >= n) throw new InputError(`The body's triangle ${Math.floor(i / 3)} refers to vertex ${indices[i]}, but there are only ${n}.`);
  }
}

function numberOption(value: number | undefined, fallback: number, lo: number, hi: number, name: string): number {
  if (value === undefined) return fallback;
  if (!Number.isFinite(value) || value < lo || value > hi) throw new InputError(`The dress option ${name} must be a number in [${lo}, ${hi}], not ${value}.`);
  return value;
}

function integerOption(value: number | undefined, fallback: number, lo: number, hi: number, name: string): number {
  const v = numberOption(value, fallback, lo, hi, name);
  if (!Number.isInteger(v)) throw new InputError(`The dress option ${name} must be an integer, not ${v}.`);
  return v;
}
