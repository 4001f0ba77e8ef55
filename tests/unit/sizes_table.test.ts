// The size table's rules on numbers whose answer is obvious.
import { describe, expect, it } from 'vitest';
import { sizeTable } from '../../web/src/body_model/sizes';

// Garments whose girths are a chart's body girths + 8 cm of design ease.
const CHART = { S: { bust: 86, waist: 68, hips: 93 }, M: { bust: 92, waist: 74, hips: 99 }, L: { bust: 98, waist: 80, hips: 105 } };
const sizes = Object.entries(CHART).map(([name, g]) => ({ name, garment: { bust: g.bust + 8, waist: g.waist + 8, hips: g.hips + 8 } }));

describe('sizeTable', () => {
  it('gives the larger size to a body between two sizes', () => {
    const t = sizeTable({ bust: 95, waist: 70, hips: 95 }, sizes, { chart: CHART });
    expect(t.recommended).toBe('L');
    expect(t.sizes[1].tight).toEqual(['bust']);
    expect(t.sizes[1].girths.bust.ease_cm).toBe(5);
    expect(t.sizes[1].girths.bust.design_ease_cm).toBe(8);
    expect(t.reason).toMatch(/M is tight at the bust/);
  });
  it('gives the size itself to a body on the chart', () => {
    expect(sizeTable({ bust: 92, waist: 74, hips: 99 }, sizes, { chart: CHART }).recommended).toBe('M');
  });
  it('says no size fits, and why, for a body far outside', () => {
    const big = sizeTable({ bust: 125, waist: 110, hips: 130 }, sizes, { chart: CHART });
    expect(big.recommended).toBeNull();
    expect(big.reason).toMatch(/^no size fits: even the largest size \(L\) is tight at the (bust|waist|hips) by \d/);
    const small = sizeTable({ bust: 60, waist: 45, hips: 62 }, sizes, { chart: CHART });
    expect(small.recommended).toBeNull();
    expect(small.reason).toMatch(/loose everywhere/);
  });
  it('without a chart: tight below 0 ease, loose past the loose margin', () => {
    const t = sizeTable({ bust: 99, waist: 70, hips: 95 }, sizes);
    expect(t.sizes[0].tight).toEqual(['bust']);
    expect(t.sizes[1].tight).toEqual([]);
    expect(t.recommended).toBe('M');
    expect(t.sizes[2].girths.waist.flag).toBe('loose');
  });
});
