// The app's Drape action in headless Chromium, on the built dist/: the demo's fit drapes live
// (frames drawn as they come), Cancel brings the fit back, a drape to the end is kept (the
// export takes it), Undo returns to the fit and Redo drapes it again, and a kept drape is in
// the autosaved work (a reload drapes the restored fit again). Screenshots of the fit and the
// kept drape in out/e2e/drape-*.png.
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { parseObj } from '../../web/src/io/obj';
import { hook, idle, maxDifference, OUT, startHarness, waitForStatus, type Harness } from './harness';

let h: Harness;

beforeAll(async () => {
  h = await startHarness();
  await h.page.goto(h.appUrl);
  expect(await waitForStatus(h.page, ['done', 'error'], 90_000)).toBe('done');
  await idle(h.page);
});

afterAll(async () => {
  await h?.close();
});

const state = () => hook(h.page, (g) => g.state());
const shown = () => hook(h.page, (g) => g.shownGarment());

describe('the Drape action', () => {
  it('draws frames while it drapes; Cancel brings the fit back', async () => {
    const fit = (await hook(h.page, (g) => g.result()))!;
    await h.page.locator('#drape').click();
    await h.page.waitForFunction(() => window.__garmentFit.state().drape.frames >= 3, null, { timeout: 60_000 });
    // Cancelled at once: the demo's drape is a few seconds long.
    const during = await hook(h.page, (g) => {
      const cancel = document.querySelector<HTMLButtonElement>('#cancel')!;
      const seen = { state: g.state().drape.state, frames: g.state().drape.frames, shown: g.shownGarment(), label: document.querySelector('#progress-label')?.textContent ?? '', cancelEnabled: !cancel.disabled };
      cancel.click();
      return seen;
    });
    expect({ state: during.state, cancelEnabled: during.cancelEnabled }, `at frame ${during.frames}`).toEqual({ state: 'running', cancelEnabled: true });
    expect(during.label).toMatch(/Draping: step \d+/);
    // The garment drawn was a frame of the drape, not the fit.
    expect(maxDifference(during.shown, fit)).toBeGreaterThan(1e-4);
    await h.page.waitForFunction(() => window.__garmentFit.state().drape.state === 'idle', null, { timeout: 30_000 });
    await idle(h.page);
    expect(maxDifference(await shown(), fit)).toBeLessThan(1e-6);
    expect(maxDifference((await hook(h.page, (g) => g.result()))!, fit)).toBe(0);
    expect(await h.page.locator('#status-line').innerText()).toMatch(/Drape cancelled/);
    expect(h.consoleErrors).toEqual([]);
  }, 120_000);

  it('keeps a finished drape (the export takes it); Undo returns to the fit', async () => {
    const fit = (await hook(h.page, (g) => g.result()))!;
    await h.page.locator('canvas').screenshot({ path: join(OUT, 'drape-fit.png') });
    await h.page.locator('#drape').click();
    await h.page.waitForFunction(() => window.__garmentFit.state().drape.frames >= 2, null, { timeout: 60_000 });
    const early = await shown();
    await h.page.waitForFunction(() => window.__garmentFit.state().drape.state === 'draped', null, { timeout: 90_000 });
    await idle(h.page);
    const s = await state();
    writeFileSync(join(OUT, 'drape-state.json'), JSON.stringify({ drape: s.drape, report: (s.report as { drape?: unknown }).drape }, null, 2));
    // Frames per second are recorded (drape-state.json), not asserted: speed is the bench's.
    expect(s.drape.frames).toBeGreaterThan(3);
    expect(s.drape.fps).toBeGreaterThan(0);
    const draped = (await hook(h.page, (g) => g.result()))!;
    expect(maxDifference(draped, fit)).toBeGreaterThan(1e-4);
    expect(maxDifference(await shown(), draped)).toBeLessThan(1e-6);
    expect(maxDifference(early, draped)).toBeGreaterThan(1e-5);   // an early frame was drawn, then later ones
    expect((s.report as { drape?: { body_crossing_edges_after: number } }).drape?.body_crossing_edges_after).toBe(0);
    await h.page.locator('canvas').screenshot({ path: join(OUT, 'drape-kept.png') });
    const obj = await hook(h.page, (g) => g.exportFile('obj'));
    const exported = parseObj(Buffer.from(obj.base64, 'base64'), obj.name).positions;
    expect(maxDifference(exported, draped)).toBeLessThan(1e-5);
    expect(await h.page.locator('#undo').getAttribute('title')).toMatch(/Undo: Drape/);
    await h.page.locator('#undo').click();
    await idle(h.page);
    expect((await state()).drape.state).toBe('idle');
    expect(maxDifference((await hook(h.page, (g) => g.result()))!, fit)).toBe(0);
    expect(maxDifference(await shown(), fit)).toBeLessThan(1e-6);
    // The export is of the fit again.
    const back = await hook(h.page, (g) => g.exportFile('obj'));
    expect(maxDifference(parseObj(Buffer.from(back.base64, 'base64'), back.name).positions, fit)).toBeLessThan(1e-5);
    // Redo drapes the same fit again: the same drape (it is made from the fit alone).
    expect(await h.page.locator('#redo').getAttribute('title')).toMatch(/Redo: Drape/);
    await h.page.locator('#redo').click();
    await h.page.waitForFunction(() => window.__garmentFit.state().drape.state === 'draped', null, { timeout: 90_000 });
    await idle(h.page);
    expect(maxDifference((await hook(h.page, (g) => g.result()))!, draped)).toBeLessThan(1e-6);
    expect(await h.page.locator('#redo').isDisabled()).toBe(true);
    expect(h.consoleErrors).toEqual([]);
  }, 150_000);

  it('a kept drape is saved with the work: a reload drapes the restored fit again', async () => {
    const draped = (await hook(h.page, (g) => g.result()))!;
    expect((await state()).drape.state).toBe('draped');
    // The kept drape was autosaved (a save scheduled when it was kept); let the debounced one land.
    await h.page.waitForTimeout(800);
    await h.page.reload();
    expect(await waitForStatus(h.page, ['done', 'error'], 90_000)).toBe('done');
    await h.page.waitForFunction(() => window.__garmentFit.state().drape.state === 'draped', null, { timeout: 90_000 });
    await idle(h.page);
    expect(maxDifference((await hook(h.page, (g) => g.result()))!, draped)).toBeLessThan(1e-6);
    // Undone, the work is saved without it: the next reload shows the fit.
    await h.page.locator('#undo').click();
    await idle(h.page);
    const fit = (await hook(h.page, (g) => g.result()))!;
    expect(maxDifference(fit, draped)).toBeGreaterThan(1e-4);
    await h.page.waitForTimeout(800);
    await h.page.reload();
    expect(await waitForStatus(h.page, ['done', 'error'], 90_000)).toBe('done');
    await idle(h.page);
    expect((await state()).drape.state).toBe('idle');
    expect(maxDifference((await hook(h.page, (g) => g.result()))!, fit)).toBeLessThan(1e-6);
    expect(h.consoleErrors).toEqual([]);
  }, 240_000);
});
