// Colours of the fit heat map: the signed distance of each garment vertex to the body.
// Red = inside the body (penetration), green = contact, light to deep blue = ease.

/** Distances within this of the body count as contact (m). */
export const CONTACT_M = 0.003;
/** Deeper than this is full red (m). */
export const PENETRATION_FULL_M = 0.01;

export const HEAT_LEGEND = [
  { label: 'inside the body', css: '#d7263d' },
  { label: `touching (≤ ${CONTACT_M * 1000} mm)`, css: '#2fa84f' },
  { label: 'ease 1 cm', css: '#7cc4e8' },
  { label: 'ease ≥ 5 cm', css: '#2a3f9e' },
] as const;

/** Linear RGB in [0, 1], 3 per vertex, written into `out`. */
export function heatColors(distance: Float32Array, cap_m: number, out = new Float32Array(3 * distance.length)): Float32Array {
  for (let i = 0; i < distance.length; i++) {
    const d = distance[i];
    let r: number, g: number, b: number;
    if (d < -0.001) {
      const s = Math.min((-d - 0.001) / (PENETRATION_FULL_M - 0.001), 1);
      r = 0.95 - 0.25 * s; g = 0.35 * (1 - s); b = 0.3 * (1 - s);
    } else if (d <= CONTACT_M) {
      r = 0.18; g = 0.66; b = 0.31;
    } else {
      // Ease: light cyan-blue near the body to deep blue at the cap (square root: more
      // contrast where small differences matter).
      const s = Math.sqrt(Math.min((d - CONTACT_M) / Math.max(cap_m - CONTACT_M, 1e-6), 1));
      r = 0.49 - 0.33 * s; g = 0.77 - 0.52 * s; b = 0.91 - 0.29 * s;
    }
    out[3 * i] = srgbToLinear(r); out[3 * i + 1] = srgbToLinear(g); out[3 * i + 2] = srgbToLinear(b);
  }
  return out;
}

/** Loading-region colours on the body: skin where t = 0, towards orange where t = 1. */
export function regionColors(t: ArrayLike<number>, out: Float32Array = new Float32Array(3 * t.length)): Float32Array {
  const skin = [0.85, 0.71, 0.6], hot = [0.98, 0.45, 0.05];
  for (let i = 0; i < t.length; i++) {
    const s = Math.min(Math.max(t[i], 0), 1);
    for (let c = 0; c < 3; c++) out[3 * i + c] = srgbToLinear(skin[c] + (hot[c] - skin[c]) * s);
  }
  return out;
}

export function srgbToLinear(c: number): number {
  return c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4);
}
