// The joint-drag preview's carried adjustment (worker/adjustment_carry.ts): the last fit's
// offsets from its alignment, turned with the surface onto a new alignment.
import { describe, expect, it } from 'vitest';
import { AdjustmentCarry } from '../../web/src/worker/adjustment_carry';

// A closed box-like ring (an open tube of 8 segments, 4 rings) around +Y.
function tube(): { positions: Float64Array; indices: Uint32Array } {
  const seg = 8, rings = 4, p: number[] = [], ix: number[] = [];
  for (let r = 0; r < rings; r++)
    for (let k = 0; k < seg; k++) {
      const a = (2 * Math.PI * k) / seg;
      p.push(0.1 * Math.cos(a), 0.1 * r, 0.1 * Math.sin(a));
    }
  for (let r = 0; r + 1 < rings; r++)
    for (let k = 0; k < seg; k++) {
      const a = r * seg + k, b = r * seg + ((k + 1) % seg), c = a + seg, d = b + seg;
      ix.push(a, c, b, b, c, d);
    }
  return { positions: Float64Array.from(p), indices: Uint32Array.from(ix) };
}

// Each point turned by `deg` about +Z, then moved by t.
function moved(p: Float64Array, deg: number, t: [number, number, number]): Float64Array {
  const c = Math.cos((deg * Math.PI) / 180), s = Math.sin((deg * Math.PI) / 180), out = new Float64Array(p.length);
  for (let i = 0; i < p.length; i += 3) {
    out[i] = c * p[i] - s * p[i + 1] + t[0];
    out[i + 1] = s * p[i] + c * p[i + 1] + t[1];
    out[i + 2] = p[i + 2] + t[2];
  }
  return out;
}

function maxDiff(a: Float64Array, b: Float64Array): number {
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

describe('the adjustment carried onto a new alignment', () => {
  const { positions: aligned, indices } = tube();
  // The "adjustment": every vertex 1 cm out from the axis, and the top ring 2 cm up.
  const adjusted = aligned.map((x, i) => (i % 3 === 1 ? x + (x > 0.25 ? 0.02 : 0) : x * 1.1));

  it('gives the fit itself back on the alignment it was measured on', () => {
    const carry = new AdjustmentCarry(indices);
    carry.remember(aligned, adjusted);
    expect(maxDiff(carry.carry(aligned), adjusted)).toBeLessThan(1e-9);
  });

  it('turns the offsets with a turned and moved alignment (a rigid motion carries the fit exactly)', () => {
    const carry = new AdjustmentCarry(indices);
    carry.remember(aligned, adjusted);
    const turned = moved(aligned, 40, [0.05, -0.02, 0.01]);
    const expected = moved(adjusted, 40, [0.05, -0.02, 0.01]);
    expect(maxDiff(carry.carry(turned), expected)).toBeLessThan(1e-8);
    // Added without turning, the offsets would be off by centimetres.
    const unturned = turned.map((x, i) => x + adjusted[i] - aligned[i]);
    expect(maxDiff(unturned, expected)).toBeGreaterThan(0.005);
  });

  it('returns the alignment unchanged before any fit, after clear(), and for another garment', () => {
    const carry = new AdjustmentCarry(indices);
    expect(carry.ready).toBe(false);
    expect(maxDiff(carry.carry(aligned), aligned)).toBe(0);
    carry.remember(aligned, adjusted);
    expect(carry.carry(aligned.subarray(0, 12)).length).toBe(12);
    carry.clear();
    expect(maxDiff(carry.carry(aligned), aligned)).toBe(0);
  });

  it('refuses a fit and an alignment of different sizes', () => {
    expect(() => new AdjustmentCarry(indices).remember(aligned, adjusted.subarray(0, 9))).toThrow(/differ in size/);
  });
});
