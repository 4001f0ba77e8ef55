// Unit detection and conversion, the one place for both (docs/contracts.md, units: inputs in
// other units are detected or declared, never guessed silently). A body's size tells its unit;
// a garment's unit is the one that makes it body-sized next to the body. Every decision comes
// back as a one-line note for the user.
import { InputError, type BindPose, type MeshData, type SkeletonData } from './types';

export type LengthUnit = 'm' | 'dm' | 'cm' | 'mm';

export const UNIT_TO_METRES: Record<LengthUnit, number> = { m: 1, dm: 0.1, cm: 0.01, mm: 0.001 };

export const UNIT_WORD: Record<LengthUnit, string> = { m: 'metres', dm: 'decimetres', cm: 'centimetres', mm: 'millimetres' };

export interface UnitsResult {
  /** The mesh in metres (the input object itself when it already was). */
  mesh: MeshData;
  units: LengthUnit;
  /** Factor applied to the coordinates (1 for metres). */
  scale: number;
  /** One line saying what was decided and why, to show (not printed here). */
  note: string;
  /** Set when something looks off although the units are clear (e.g. the body is not +Y up). */
  warning?: string;
}

export interface DetectUnitsOptions {
  /** Units the user declared: no detection, only conversion. */
  declared?: LengthUnit;
  /** Height (m) of the body the mesh goes with: the mesh is then a garment, sized against it. */
  bodyHeight?: number;
}

/** Lower and upper corners of the box around points stored 3 per entry. */
export function bounds(positions: Float64Array): [number[], number[]] {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i < positions.length; i += 3) {
    for (let k = 0; k < 3; k++) {
      const v = positions[i + k];
      if (v < lo[k]) lo[k] = v;
      if (v > hi[k]) hi[k] = v;
    }
  }
  return [lo, hi];
}

export function extents(positions: Float64Array): [number, number, number] {
  const [lo, hi] = bounds(positions);
  return [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
}

function scaled(mesh: MeshData, s: number): MeshData {
  if (s === 1) return mesh;
  const p = new Float64Array(mesh.positions.length);
  for (let i = 0; i < p.length; i++) p[i] = mesh.positions[i] * s;
  const out: MeshData = { positions: p, indices: mesh.indices };
  if (mesh.pieces) out.pieces = mesh.pieces;
  return out;
}

const fmt = (x: number) => (x >= 100 ? x.toFixed(0) : x >= 10 ? x.toFixed(1) : x.toFixed(3));

/**
 * Detects the length unit of a mesh and converts it to metres.
 * - A body (no `bodyHeight`): by its size, the largest bounding-box extent (the Y extent for an
 *   upright body; the largest one also covers seated or lying bodies and wrong up axes):
 *   0.5–3 → m, 5–30 → dm (MakeHuman's native unit), 50–300 → cm, 500–3000 → mm.
 *   The plain human range is 1.4–2.2 in metres; the windows are wider for children and poses.
 *   Sizes in the gaps between windows are refused: the user must declare the units.
 * - A garment (`bodyHeight` in metres): the first unit of m, dm, cm, mm that makes the garment's
 *   largest extent between 0.05 and 1.5 times the body height.
 */
export function detectUnits(mesh: MeshData, what: string, options: DetectUnitsOptions = {}): UnitsResult {
  const ext = extents(mesh.positions);
  const size = Math.max(ext[0], ext[1], ext[2]);
  if (!Number.isFinite(size) || size <= 0) throw new InputError(`${what} has no extent (all vertices at one point)`);
  if (options.declared) {
    const s = UNIT_TO_METRES[options.declared];
    return { mesh: scaled(mesh, s), units: options.declared, scale: s, note: `${what}: units declared as ${UNIT_WORD[options.declared]}` };
  }
  const order: LengthUnit[] = ['m', 'dm', 'cm', 'mm'];
  if (options.bodyHeight !== undefined) {
    const h = options.bodyHeight;
    for (const u of order) {
      const r = (size * UNIT_TO_METRES[u]) / h;
      if (r >= 0.05 && r <= 1.5) {
        const s = UNIT_TO_METRES[u];
        const note = u === 'm'
          ? `${what}: metres (size ${fmt(size)} m next to a ${fmt(h)} m body)`
          : `${what}: read as ${UNIT_WORD[u]} (size ${fmt(size)}, i.e. ${fmt(size * s)} m next to a ${fmt(h)} m body), converted to metres`;
        return { mesh: scaled(mesh, s), units: u, scale: s, note };
      }
    }
    throw new InputError(`${what}: cannot tell its units (largest extent ${fmt(size)} against a ${fmt(h)} m body); declare them (m, dm, cm or mm)`);
  }
  for (const u of order) {
    const s = UNIT_TO_METRES[u];
    const m = size * s;
    if (m >= 0.5 && m < 3) {
      let warning: string | undefined;
      const axis = ext[0] >= ext[2] ? 0 : 2;
      if (ext[axis] > 1.5 * ext[1]) {
        warning = `${what}: its largest extent is along ${'XYZ'[axis]}, not Y; is the body +Y up?`;
      }
      const note = u === 'm'
        ? `${what}: metres (size ${fmt(m)} m)`
        : `${what}: read as ${UNIT_WORD[u]} (size ${fmt(size)}, i.e. ${fmt(m)} m), converted to metres`;
      const res: UnitsResult = { mesh: scaled(mesh, s), units: u, scale: s, note };
      if (warning) res.warning = warning;
      return res;
    }
  }
  throw new InputError(`${what}: cannot tell its units from its size ${fmt(size)} (a body is 0.5-3 m, 50-300 cm or 500-3000 mm); declare them (m, dm, cm or mm)`);
}

/** A copy of coordinates times `s` (the array itself when `s` is 1). */
export function scaledPositions(a: Float64Array, s: number): Float64Array {
  if (s === 1) return a;
  const out = new Float64Array(a.length);
  for (let i = 0; i < a.length; i++) out[i] = a[i] * s;
  return out;
}

/** Coordinates in metres back in a unit of `metresPerUnit` metres (the array itself when it is 1). */
export function positionsInUnits(a: Float64Array, metresPerUnit: number): Float64Array {
  if (metresPerUnit === 1) return a;
  const out = new Float64Array(a.length);
  for (let i = 0; i < a.length; i++) out[i] = a[i] / metresPerUnit;
  return out;
}

/** A body as one file gives it: its mesh, and the skeleton (a glTF skin) and bind pose read from the same file. */
export interface BodyFromFile {
  mesh: MeshData;
  skeleton?: SkeletonData;
  bindPose?: BindPose;
}

/** A body in metres, and how its units were decided. */
export interface BodyInMetres extends BodyFromFile {
  units: UnitsResult;
}

/**
 * The one rule for a body's units (docs/contracts.md, units): the mesh's size tells them
 * (detectUnits), and a skeleton or bind pose read from the same file shares them, so they are
 * converted with it. A skeleton from a skeleton JSON file is in metres already (the JSON
 * declares its units): the caller passes it beside, not here.
 */
export function bodyInMetres(body: BodyFromFile, what: string): BodyInMetres {
  const units = detectUnits(body.mesh, what);
  const k = units.scale;
  const out: BodyInMetres = { mesh: units.mesh, units };
  const s = body.skeleton;
  if (s) out.skeleton = k === 1 ? s : { ...s, heads: scaledPositions(s.heads, k), tails: scaledPositions(s.tails, k) };
  const b = body.bindPose;
  if (b) out.bindPose = k === 1 ? b : { positions: scaledPositions(b.positions, k), heads: scaledPositions(b.heads, k), tails: scaledPositions(b.tails, k) };
  return out;
}

/** A garment's units, sized against the body it goes on (`body` in metres, +Y up). */
export function garmentInMetres(garment: MeshData, what: string, body: MeshData): UnitsResult {
  return detectUnits(garment, what, { bodyHeight: extents(body.positions)[1] });
}
