// The app in headless Chromium, on the built dist/: demo, display, each editing tool, export,
// bad files, autosave. Tests share one page and run in order (each leaves the app idle).
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import validator from 'gltf-validator';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { readGarmentDocument } from '../../web/src/io/garment_document';
import { readGltf } from '../../web/src/io/gltf';
import { parseObj } from '../../web/src/io/obj';
import { WebIO } from '@gltf-transform/core';
import { countPngPixels, drag, fabricShown, hook, idle, maxDifference, OUT, ROOT, startHarness, waitForStatus, type Harness } from './harness';

let h: Harness;

beforeAll(async () => {
  h = await startHarness();
  await h.page.goto(h.appUrl);
  await waitForStatus(h.page, ['done', 'error']);
});

afterAll(async () => {
  await h?.close();
});

describe('garment-fit app', () => {
  it('loads the demo and fits it with no console errors and no foreign requests', async () => {
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    const s = await hook(h.page, (g) => g.state());
    expect(s.body?.demoId).toBeTruthy();
    expect(s.garment?.vertices).toBeGreaterThan(100);
    expect(s.fits).toBeGreaterThanOrEqual(1);
    expect(s.report).toBeTruthy();
    expect(await h.page.locator('#metrics').innerText()).toMatch(/inside the body/i);
    await idle(h.page);
    expect(h.consoleErrors).toEqual([]);
    expect(h.foreignRequests).toEqual([]);
  });

  it('shows the demo dress in its own fabric, the woven check of its texture; the heat map is an option', async () => {
    // The look (the GLB the export writes, loaded once) is drawn by default, not the heat map.
    expect(await h.page.locator('#show-heatmap').isChecked()).toBe(false);
    await h.page.waitForFunction(() => window.__garmentFit.state().garmentLook === 'textured');
    await idle(h.page);
    const check = await countPngPixels(h.page, await h.page.locator('canvas').screenshot({ path: join(OUT, 'demo-textured.png') }));
    const shown = fabricShown(check);
    writeFileSync(join(OUT, 'demo-fabric.txt'), `${shown.why}\n`);
    expect(shown.ok, shown.why).toBe(true);
    // From behind, across the seam where the check's u wraps: the same check, no seam to see.
    const canvas = (await h.page.locator('canvas').boundingBox())!;
    const centre = { x: canvas.x + canvas.width / 2, y: canvas.y + canvas.height / 2 };
    const half = { x: centre.x + canvas.height / 2, y: centre.y }; // OrbitControls: 2 pi per canvas height
    await drag(h.page, centre, half, 20);
    await idle(h.page);
    const back = await countPngPixels(h.page, await h.page.locator('canvas').screenshot({ path: join(OUT, 'demo-textured-back.png') }));
    expect(fabricShown(back).ok, fabricShown(back).why).toBe(true);
    await drag(h.page, half, centre, 20);
    await idle(h.page);
    // The heat map replaces it while it is on: the check's mix of blue and green goes.
    await h.page.locator('#show-heatmap').check();
    expect((await hook(h.page, (g) => g.state())).garmentLook).toBe('plain');
    await h.page.waitForTimeout(200);
    const heat = await countPngPixels(h.page, await h.page.locator('canvas').screenshot());
    expect(fabricShown(heat).ok).toBe(false);
    expect(heat.garment / (heat.width * heat.height)).toBeGreaterThan(0.02);
    expect(await h.page.locator('#heat-legend').evaluate((e) => (e as HTMLElement).hidden)).toBe(false);
    await h.page.locator('#show-heatmap').uncheck();
    expect((await hook(h.page, (g) => g.state())).garmentLook).toBe('textured');
  });

  it('shows the garment on the body (pixels of the canvas)', async () => {
    await h.page.locator('#show-heatmap').check();
    await h.page.screenshot({ path: join(OUT, 'demo-heatmap.png') });
    await h.page.locator('#show-heatmap').uncheck();
    const px = await hook(h.page, (g) => g.pixelStats());
    const total = px.width * px.height;
    // The dress covers the torso: a few percent of the view is garment blue, some is skin.
    expect(px.garment / total).toBeGreaterThan(0.02);
    expect(px.skin / total).toBeGreaterThan(0.01);
    await h.page.screenshot({ path: join(OUT, 'demo-plain.png') });
    // The same on a screenshot of the canvas as composited on screen.
    const shot = await countPngPixels(h.page, await h.page.locator('canvas').screenshot());
    expect(shot.garment / (shot.width * shot.height)).toBeGreaterThan(0.02);
    expect(shot.skin / (shot.width * shot.height)).toBeGreaterThan(0.01);
    // Without the garment there is no garment blue left.
    await h.page.locator('#show-garment').uncheck();
    const bare = await countPngPixels(h.page, await h.page.locator('canvas').screenshot());
    expect(bare.garment).toBeLessThan(shot.garment / 20);
    await h.page.locator('#show-garment').check();
    await h.page.locator('#show-heatmap').check();
  });

  it('dragging a garment-skeleton joint changes the fit, and undo restores it', async () => {
    await h.page.keyboard.press('s');
    const before = await hook(h.page, (g) => g.result());
    const shown = await hook(h.page, (g) => g.state().shownJoints);
    expect(shown.length).toBeGreaterThan(3);
    expect(shown.some((n) => /finger|toe|eye|jaw/i.test(n))).toBe(false);
    const name = shown.find((n) => /spine0?3|spine02|spine04|chest/i.test(n)) ?? shown[Math.floor(shown.length / 2)];
    const joint = await h.page.evaluate((n) => window.__garmentFit.jointScreen(n), name);
    expect(joint).toBeTruthy();
    await h.page.screenshot({ path: join(OUT, 'tool-skeleton.png') });
    await drag(h.page, joint!, { x: joint!.x + 45, y: joint!.y + 10 });
    await waitForStatus(h.page, ['done', 'error']);
    await idle(h.page);
    const s = await hook(h.page, (g) => g.state());
    expect(s.history.undo).toBe('Move joint');
    expect(s.lastError).toBeNull();
    const after = await hook(h.page, (g) => g.result());
    expect(maxDifference(before!, after!)).toBeGreaterThan(0.002);
    await h.page.screenshot({ path: join(OUT, 'tool-skeleton-dragged.png') });
    await h.page.keyboard.press('Control+z');
    await idle(h.page);
    const undone = await hook(h.page, (g) => g.result());
    expect(maxDifference(before!, undone!)).toBeLessThan(maxDifference(before!, after!));
  });

  it('a joint drag shows the garment following the pointer before the release, and the pause its complete fit', async () => {
    await h.page.keyboard.press('s');
    await idle(h.page);
    const fitsBefore = (await hook(h.page, (g) => g.state())).fits;
    const previews = await hook(h.page, (g) => g.perf().dragPreview_ms.length);
    const before = await hook(h.page, (g) => g.shownGarment());
    const shown = await hook(h.page, (g) => g.state().shownJoints);
    const name = shown.find((n) => /spine0?3|spine02|spine04|chest/i.test(n)) ?? shown[Math.floor(shown.length / 2)];
    const joint = (await h.page.evaluate((n) => window.__garmentFit.jointScreen(n), name))!;
    await h.page.mouse.move(joint.x, joint.y);
    await h.page.mouse.down();
    for (let i = 1; i <= 6; i++) {
      await h.page.mouse.move(joint.x + 6 * i, joint.y + 2 * i);
      await h.page.waitForTimeout(20);
    }
    // Still held: a preview came, it moved the garment, and it is not a fit (no edit yet).
    await h.page.waitForFunction((n) => window.__garmentFit.perf().dragPreview_ms.length > n, previews, { timeout: 20_000 });
    const during = await hook(h.page, (g) => g.shownGarment());
    expect(maxDifference(before, during)).toBeGreaterThan(0.002);
    expect((await hook(h.page, (g) => g.state())).fits).toBe(fitsBefore);
    // The pointer rests: the complete fit of the dragged skeleton is shown, still before the release.
    await h.page.waitForFunction(() => window.__garmentFit.perf().dragShowsCompleteFit, null, { timeout: 20_000 });
    const paused = await hook(h.page, (g) => g.shownGarment());
    await h.page.mouse.up();
    await waitForStatus(h.page, ['done', 'error']);
    await idle(h.page);
    const s = await hook(h.page, (g) => g.state());
    expect(s.history.undo).toBe('Move joint');
    expect(s.fits).toBe(fitsBefore + 1);
    // The release's fit is the one the pause showed (to 0.1 mm; the shown garment is float32).
    expect(maxDifference(paused, (await hook(h.page, (g) => g.result()))!)).toBeLessThan(1e-4);
    await h.page.keyboard.press('Control+z');
    await idle(h.page);
  });

  it('a painted stroke changes the loading-region values', async () => {
    await h.page.keyboard.press('r');
    const before = await hook(h.page, (g) => g.regions());
    expect(before).toBeTruthy();
    const body = await hook(h.page, (g) => g.state().body);
    // A stroke across the belly, 1 m above the soles.
    const start = await h.page.evaluate(() => window.__garmentFit.frontPoint('body', 1.0));
    expect(start).toBeTruthy();
    await h.page.locator('#brush-radius').fill('8');
    await drag(h.page, { x: start!.x - 20, y: start!.y }, { x: start!.x + 20, y: start!.y + 15 });
    await idle(h.page);
    const after = await hook(h.page, (g) => g.regions());
    let changed = 0;
    for (let i = 0; i < before!.length; i++) if (Math.abs(after![i] - before![i]) > 1e-6) changed++;
    expect(changed).toBeGreaterThan(10);
    expect(after!.every((t) => t >= 0 && t <= 1)).toBe(true);
    expect(body?.vertices).toBe(after!.length);
    await h.page.screenshot({ path: join(OUT, 'tool-regions.png') });
    const s = await hook(h.page, (g) => g.state());
    expect(s.history.undo).toBe('Paint regions');
  });

  it('undo and redo show the fits kept from before at once, without fitting again', async () => {
    const painted = await hook(h.page, (g) => ({ result: g.result(), fits: g.perf().fitWall_ms.length }));
    await h.page.keyboard.press('Control+z');
    await idle(h.page);
    const undone = await hook(h.page, (g) => ({ result: g.result(), edit: g.perf().edits.at(-1), history: g.state().history, status: g.status() }));
    expect(undone.history.redo).toBe('Paint regions');
    expect(undone.edit?.cached).toBe(true);
    expect(undone.status).toBe('done');
    expect(maxDifference(undone.result!, painted.result!)).toBeGreaterThan(1e-6);
    await h.page.keyboard.press('Control+Shift+z');
    await idle(h.page);
    const redone = await hook(h.page, (g) => ({ result: g.result(), edit: g.perf().edits.at(-1), history: g.state().history, fits: g.perf().fitWall_ms.length }));
    expect(redone.history.undo).toBe('Paint regions');
    expect(redone.edit?.cached).toBe(true);
    expect(maxDifference(redone.result!, painted.result!)).toBe(0);
    expect(redone.fits).toBe(painted.fits);
  });

  it('a girth placed on the garment is measured, and editing it changes its length', async () => {
    await h.page.keyboard.press('g');
    const p = await h.page.evaluate(() => window.__garmentFit.frontPoint('garment', 1.0));
    expect(p).toBeTruthy();
    await h.page.mouse.click(p!.x, p!.y);
    await h.page.waitForFunction(() => window.__garmentFit.state().girths.some((g) => g.garment_m !== null), null, { timeout: 20_000 });
    const g0 = (await hook(h.page, (g) => g.state().girths))[0];
    expect(g0.garment_m!).toBeGreaterThan(0.4);
    expect(g0.body_m!).toBeGreaterThan(0.3);
    await h.page.screenshot({ path: join(OUT, 'tool-girth.png') });

    // Drag the front control point outwards (down-right on screen is away from the body's centre
    // only by accident: move it towards the camera's right and check the length changes).
    const handle = await h.page.evaluate((id) => window.__garmentFit.girthHandleScreen(id, 0), g0.id);
    expect(handle).toBeTruthy();
    await drag(h.page, handle!, { x: handle!.x + 40, y: handle!.y + 4 });
    await waitForStatus(h.page, ['done', 'error']);
    await idle(h.page);
    const g1 = (await hook(h.page, (g) => g.state().girths))[0];
    expect(g1.target_m).not.toBeNull();
    expect(Math.abs(g1.target_m! - g0.garment_m!)).toBeGreaterThan(0.005);
    await h.page.screenshot({ path: join(OUT, 'tool-girth-edited.png') });

    // +1 cm twice: the target grows by 2 cm and the fitted garment's girth follows.
    await h.page.locator('#girth-loosen').click();
    await idle(h.page);
    await h.page.locator('#girth-loosen').click();
    await idle(h.page);
    const g2 = (await hook(h.page, (g) => g.state().girths))[0];
    expect(g2.target_m! - g1.target_m!).toBeCloseTo(0.02, 3);
    expect(g2.garment_m!).not.toBeCloseTo(g1.garment_m!, 4);
    expect(await h.page.locator('#girth-list').innerText()).toMatch(/ease/);
  });

  it('exports a GLB that reads back and passes glTF-Validator, and an OBJ that reads back', async () => {
    const result = await hook(h.page, (g) => g.result());
    const [glbDownload] = await Promise.all([h.page.waitForEvent('download'), h.page.locator('#export-glb').click()]);
    const glbPath = join(OUT, glbDownload.suggestedFilename());
    await glbDownload.saveAs(glbPath);
    const glb = new Uint8Array(readFileSync(glbPath));
    // Read back as a garment (its vertices as written, UV seams split); as a body (readGltf,
    // which welds the seams) for its rig.
    const back = await readGarmentDocument('exported.glb', glb);
    expect(back.mesh.positions.length).toBe(result!.length);
    expect(maxDifference(back.mesh.positions, result!)).toBeLessThan(1e-5);
    const read = readGltf(glb, 'exported.glb');
    const report = await validator.validateBytes(glb, { uri: 'exported.glb' });
    expect(report.issues.messages.filter((m) => m.severity === 0)).toEqual([]);
    expect(report.issues.numErrors).toBe(0);
    // The demo body is a rigged glTF: the garment comes rigged on its skeleton, shown as fitted.
    expect(read.skeleton?.names.length).toBe((await hook(h.page, (g) => g.state().body))!.joints);
    expect(read.skin).toBeDefined();
    expect(await h.page.locator('#status-line').innerText()).toMatch(/rigged on the body's \d+ joints/);
    // What the view shows: the demo dress's own file, fitted: its UVs, material and texture image as they were.
    const doc = await new WebIO().readBinary(glb);
    const [prim] = doc.getRoot().listMeshes().flatMap((m) => m.listPrimitives());
    expect(prim.getAttribute('TEXCOORD_0')?.getCount()).toBe(prim.getAttribute('POSITION')!.getCount());
    const texture = prim.getMaterial()?.getBaseColorTexture();
    expect(Buffer.from(texture!.getImage()!).equals(readFileSync(join(ROOT, 'public', 'demo', 'fabric_check.png')))).toBe(true);

    const [objDownload] = await Promise.all([h.page.waitForEvent('download'), h.page.locator('#export-obj').click()]);
    const objPath = join(OUT, objDownload.suggestedFilename());
    await objDownload.saveAs(objPath);
    const obj = parseObj(readFileSync(objPath), 'exported.obj');
    expect(obj.positions.length).toBe(result!.length);
    expect(maxDifference(obj.positions, result!)).toBeLessThan(1e-6);
  });

  it('"Try the rig" turns a joint of the rigged demo body and moves the garment with it, then back', async () => {
    await h.page.locator('#rig-test').waitFor({ state: 'visible' });
    const fitted = (await hook(h.page, (g) => g.result()))!;
    // The demo dress has no sleeves: a thigh moves its skirt.
    const options = await h.page.locator('#rig-joint option').allTextContents();
    expect(options[0]).toMatch(/upper_?arm|upper_?leg|thigh/i);
    await h.page.locator('#rig-joint').selectOption({ label: options.find((o) => /upper_?leg|thigh/i.test(o))! });
    await h.page.locator('#rig-angle').fill('40');
    await h.page.waitForFunction((f) => {
      const p = window.__garmentFit.shownGarment();
      return p.some((x, i) => Math.abs(x - f[i]) > 0.02);
    }, fitted);
    // Part of the garment moved (the limb's), not all of it.
    const turned = await hook(h.page, (g) => g.shownGarment());
    let moved = 0;
    for (let v = 0; v < turned.length / 3; v++) if (Math.hypot(turned[3 * v] - fitted[3 * v], turned[3 * v + 1] - fitted[3 * v + 1]) > 0.01) moved++;
    expect(moved).toBeGreaterThan(20);
    expect(moved).toBeLessThan(turned.length / 3);
    await h.page.locator('#rig-angle').fill('0');
    await h.page.waitForFunction((f) => window.__garmentFit.shownGarment().every((x, i) => Math.abs(x - f[i]) < 1e-5), fitted);
  });

  it('a malformed file shows a clear error and the page keeps its work', async () => {
    const before = await hook(h.page, (g) => g.state());
    await h.page.locator('#file-garment').setInputFiles({ name: 'broken.obj', mimeType: 'text/plain', buffer: Buffer.from('v 0 0 0\nv 1 0 0\nf 1 2 7\n') });
    await h.page.locator('#error').waitFor({ state: 'visible' });
    const text = await h.page.locator('#error-text').innerText();
    expect(text).toMatch(/broken\.obj/);
    await h.page.screenshot({ path: join(OUT, 'error-bad-file.png') });
    await h.page.locator('#file-body').setInputFiles({ name: 'body.glb', mimeType: 'model/gltf-binary', buffer: Buffer.from('glTF not really') });
    await h.page.waitForFunction(() => /body\.glb/.test(document.getElementById('error-text')?.textContent ?? ''));
    const after = await hook(h.page, (g) => g.state());
    expect(after.garment).toEqual(before.garment);
    expect(after.body).toEqual(before.body);
    expect(after.status).toBe('done');
    await h.page.locator('#error-close').click();
  });

  it('autosaves, so that a reload restores the edits', async () => {
    const before = await hook(h.page, (g) => g.state());
    await h.page.waitForFunction(() => window.__garmentFit.state().autosaves > 0, null, { timeout: 10_000 });
    // Let the last debounced save land.
    await h.page.waitForTimeout(800);
    await h.page.reload();
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    await idle(h.page);
    const after = await hook(h.page, (g) => g.state());
    expect(after.girths.length).toBe(before.girths.length);
    expect(after.girths[0].target_m).toBeCloseTo(before.girths[0].target_m!, 6);
    expect(after.garmentSkeleton?.heads).toEqual(before.garmentSkeleton?.heads);
    expect(await h.page.locator('#status-line').innerText()).toMatch(/Fitted/);
    // The body's rig is saved too: a GLB export after the reload is still rigged.
    const glb = await hook(h.page, (g) => g.exportFile('glb'));
    expect(readGltf(new Uint8Array(Buffer.from(glb.base64, 'base64')), glb.name).skin).toBeDefined();
  });

  it('cancel stops a fit, and the worker restarts with the inputs re-sent', async () => {
    const starts = (await hook(h.page, (g) => g.state())).workerStarts;
    const options = await h.page.locator('#demo-body option').evaluateAll((os) => os.map((o) => (o as HTMLOptionElement).value));
    const current = (await hook(h.page, (g) => g.state())).body?.demoId;
    const other = options.find((o) => o !== current)!;
    // A new body is a full fit (hundreds of ms at least); Cancel is clicked the moment the
    // fit starts (in the page, so no round trip can miss it).
    await h.page.evaluate((id) => new Promise<void>((resolve) => {
      const html = document.documentElement;
      const o = new MutationObserver(() => {
        if (html.dataset.fitStatus !== 'fitting' || !window.__garmentFit.state().fitRunning) return;
        o.disconnect();
        (document.getElementById('cancel') as HTMLButtonElement).click();
        resolve();
      });
      o.observe(html, { attributes: true, attributeFilter: ['data-fit-status'] });
      const select = document.getElementById('demo-body') as HTMLSelectElement;
      select.value = id;
      select.dispatchEvent(new Event('change'));
    }), other);
    await idle(h.page);
    const s = await hook(h.page, (g) => g.state());
    expect(s.workerStarts).toBe(starts + 1);
    expect(s.body?.demoId).toBe(other);
    expect(await h.page.locator('#status-line').innerText()).toMatch(/cancel/i);
    await h.page.locator('#fit').click();
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    await idle(h.page);
    expect((await hook(h.page, (g) => g.state())).lastError).toBeNull();
    await h.page.screenshot({ path: join(OUT, 'other-body.png') });
    writeFileSync(join(OUT, 'console-errors.json'), JSON.stringify(h.consoleErrors, null, 2));
    expect(h.consoleErrors).toEqual([]);
  });

  it('installs the test hook only when the URL asks for it, as the tests do', async () => {
    expect(await h.page.evaluate(() => typeof window.__garmentFit)).toBe('object');
    const plain = await h.newPage();
    try {
      await plain.goto(h.url);
      // The app has started (its status is set at once), and no hook came with it.
      await plain.waitForFunction(() => !!document.documentElement.dataset.fitStatus);
      expect(await plain.evaluate(() => typeof window.__garmentFit)).toBe('undefined');
    } finally {
      await plain.close();
    }
  });
});

declare global {
  interface Window {
    __garmentFit: import('../../web/src/app/test_hook').GarmentFitHook;
  }
}
