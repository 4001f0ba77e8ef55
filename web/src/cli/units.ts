// Units of the CLI's inputs: the core works in metres. A body is recognised by its height
// (a person is 0.4-2.6 m tall); a garment is compared with the body. Conversions are reported
// as notes, never made silently; what cannot be recognised is refused.
import { InputError, type MeshData, type SkeletonData } from '../io/types';

const UNITS: [name: string, toMetres: number][] = [['m', 1], ['cm', 0.01], ['mm', 0.001]];

function extent(p: Float64Array, axis: number): number {
  let lo = Infinity, hi = -Infinity;
  for (let i = axis; i < p.length; i += 3) {
    if (p[i] < lo) lo = p[i];
    if (p[i] > hi) hi = p[i];
  }
  return hi - lo;
}

function scale(a: Float64Array, s: number): void {
  for (let i = 0; i < a.length; i++) a[i] *= s;
}

export interface Units {
  notes: string[];
  /** The fitted garment back in the garment file's own units. */
  toGarmentUnits(m: MeshData): MeshData;
}

export function normaliseUnits(body: MeshData, skeleton: SkeletonData, garment: MeshData, bodyName: string, garmentName: string): Units {
  const notes: string[] = [];
  const height = extent(body.positions, 1);
  const bodyUnit = UNITS.find(([, s]) => height * s >= 0.4 && height * s <= 2.6);
  if (!bodyUnit) throw new InputError(`${bodyName} is ${height.toPrecision(3)} units tall: not a human body in metres, centimetres or millimetres`);
  if (bodyUnit[1] !== 1) {
    notes.push(`${bodyName} is ${height.toPrecision(4)} units tall: taken as ${bodyUnit[0]}, converted to metres`);
    scale(body.positions, bodyUnit[1]);
    // A skeleton from the same glTF shares the body's units; a JSON skeleton declares its own.
    if (extent(skeleton.heads, 1) > 2.6 * 3) {
      scale(skeleton.heads, bodyUnit[1]);
      scale(skeleton.tails, bodyUnit[1]);
    }
  }
  const bodyHeight = height * bodyUnit[1];
  const size = Math.max(extent(garment.positions, 0), extent(garment.positions, 1), extent(garment.positions, 2));
  // A garment is between a few centimetres (a collar) and twice the body's height.
  const garmentUnit = UNITS.find(([, s]) => size * s >= 0.02 && size * s <= 2 * bodyHeight);
  if (!garmentUnit) throw new InputError(`${garmentName} is ${size.toPrecision(3)} units across next to a ${bodyHeight.toFixed(2)} m body: its units are not metres, centimetres or millimetres`);
  if (garmentUnit[1] !== 1) {
    notes.push(`${garmentName} is ${size.toPrecision(4)} units across: taken as ${garmentUnit[0]}, converted to metres`);
    scale(garment.positions, garmentUnit[1]);
  }
  return {
    notes,
    toGarmentUnits(m) {
      if (garmentUnit[1] === 1) return m;
      const p = Float64Array.from(m.positions);
      scale(p, 1 / garmentUnit[1]);
      return { ...m, positions: p };
    },
  };
}
