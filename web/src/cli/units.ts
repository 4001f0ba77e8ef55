// Units of the CLI's inputs (the core works in metres): detection by io/units.ts; a conversion
// is reported as a one-line note, never made silently.
import { detectUnits } from '../io/units';
import { checkSkeletonFitsBody } from '../io/skeleton';
import type { MeshData, SkeletonData } from '../io/types';

export interface Units {
  body: MeshData;
  garment: MeshData;
  notes: string[];
  /** Metres per unit of the body file (1 unless it was converted). */
  bodyScale: number;
  /** Metres per unit of the garment file. */
  garmentScale: number;
  /** The fitted garment back in the garment file's own units. */
  toGarmentUnits(m: MeshData): MeshData;
}

function heightOf(p: Float64Array): number {
  let lo = Infinity, hi = -Infinity;
  for (let i = 1; i < p.length; i += 3) lo = Math.min(lo, p[i]), hi = Math.max(hi, p[i]);
  return hi - lo;
}

export function normaliseUnits(body: MeshData, skeleton: SkeletonData, garment: MeshData, bodyName: string, garmentName: string): Units {
  const b = detectUnits(body, bodyName);
  const g = detectUnits(garment, garmentName, { bodyHeight: heightOf(b.mesh.positions) });
  const notes = [b, g].filter((u) => u.scale !== 1).map((u) => u.note);
  // A skeleton read from the body's glTF shares its units (a JSON skeleton declares its own).
  if (b.scale !== 1 && heightOf(skeleton.heads) > 3) {
    for (let i = 0; i < skeleton.heads.length; i++) skeleton.heads[i] *= b.scale, skeleton.tails[i] *= b.scale;
  }
  checkSkeletonFitsBody(skeleton, b.mesh.positions, bodyName);
  return {
    body: b.mesh,
    garment: g.mesh,
    notes,
    bodyScale: b.scale,
    garmentScale: g.scale,
    toGarmentUnits(m) {
      if (g.scale === 1) return m;
      return { ...m, positions: m.positions.map((x) => x / g.scale) };
    },
  };
}
