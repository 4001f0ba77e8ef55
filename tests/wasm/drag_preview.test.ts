// A joint drag's preview and release through the real WASM core: the preview aligns the garment
// to the dragged skeleton; the release sets that skeleton again, which keeps the alignment (no
// second precompute or solve), and its fit equals a fit from scratch on that skeleton.
import { beforeAll, describe, expect, it } from 'vitest';
import type { FitSession, GarmentFitCore } from '../../web/src/core/core';
import { loadCoreNode } from '../../web/src/core/node';
import { armBody, armSkeleton, sleeve } from './fixtures';

let core: GarmentFitCore;
beforeAll(async () => {
  core = await loadCoreNode();
});

const VIEW: [number, number, number] = [0, 0, -1];

// A sleeve thinner than the arm (the adjustment pushes it out), made for the straight arm and
// fitted onto the arm bent 45 degrees.
function session(): FitSession {
  const s = core.createSession();
  s.setBody(armBody(45));
  s.setBodySkeleton(armSkeleton(45));
  s.setGarment(sleeve(0.035));
  const g = armSkeleton(0);
  s.setGarmentSkeleton(g.heads, g.tails);
  return s;
}

// The straight arm's skeleton with the elbow dragged 1 cm up (the upper arm's tail follows).
function dragged(): { heads: Float64Array; tails: Float64Array } {
  const g = armSkeleton(0);
  g.heads[4] += 0.01;
  g.tails[1] += 0.01;
  return { heads: g.heads, tails: g.tails };
}

function maxDiff(a: Float64Array, b: Float64Array): number {
  let m = 0;
  for (let i = 0; i < a.length; i++) m = Math.max(m, Math.abs(a[i] - b[i]));
  return m;
}

describe('joint drag: preview, then release', () => {
  it('keeps the alignment when the release sets the previewed skeleton again, and fits as from scratch', () => {
    const s = session();
    s.run('adjust');
    const first = s.result();
    const d = dragged();
    // The preview: embedded, aligned (the adjustment is not run).
    s.embedGarmentSkeleton(d.heads, d.tails, VIEW);
    s.run('align');
    expect(s.report().timings_ms.align_solve).toBeGreaterThan(0);
    expect(s.report().stages_done).toBe(2);
    const aligned = s.result();
    expect(maxDiff(aligned, first)).toBeGreaterThan(0.001);
    // The release: the same draft embedded again, then the fit. Nothing of the alignment re-runs.
    const again = s.embedGarmentSkeleton(d.heads, d.tails, VIEW);
    expect(s.report().stages_done).toBe(2);
    s.setGarmentSkeleton(again.heads, again.tails);   // the app's edit sets it once more
    s.run('adjust');
    const t = s.report().timings_ms;
    expect(t.align_precompute).toBeUndefined();
    expect(t.align_solve).toBeUndefined();
    expect(t.adjust).toBeGreaterThan(0);
    const released = s.result();
    s.dispose();

    const fresh = session();
    fresh.embedGarmentSkeleton(d.heads, d.tails, VIEW);
    fresh.run('adjust');
    expect(maxDiff(released, fresh.result())).toBeLessThan(1e-4);
    fresh.dispose();
  });

  it('re-aligns when the skeleton set differs from the one in effect by any joint', () => {
    const s = session();
    s.run('align');
    const d = dragged();
    d.heads[4] += 1e-9;
    s.setGarmentSkeleton(d.heads, d.tails);
    expect(s.report().stages_done).toBe(1);
    s.run('align');
    expect(s.report().timings_ms.align_precompute).toBeGreaterThan(0);
    s.dispose();
  });
});
