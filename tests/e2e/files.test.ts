// Loading the user's own files: an OBJ body with its skeleton JSON, an OBJ garment, a saved
// project, regions JSON; bad ones are refused with a message and the work stays.
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { makeDemoDress } from '../../web/src/demo/dress';
import { readGltf } from '../../web/src/io/gltf';
import { writeObj } from '../../web/src/io/obj';
import { skeletonToJson } from '../../web/src/io/skeleton';
import { hook, idle, OUT, ROOT, startHarness, waitForStatus, type Harness } from './harness';

let h: Harness;
const tall = readGltf(readFileSync(join(ROOT, 'public', 'demo', 'male_tall.glb')), 'male_tall.glb');

beforeAll(async () => {
  h = await startHarness();
  await h.page.goto(h.url);
  await waitForStatus(h.page, ['done', 'error']);
  await idle(h.page);
});

afterAll(async () => {
  await h?.close();
});

describe('loading files', () => {
  it('an OBJ body chosen together with its skeleton JSON replaces the body and is fitted', async () => {
    await h.page.locator('#file-body').setInputFiles([
      { name: 'tall.obj', mimeType: 'text/plain', buffer: Buffer.from(writeObj(tall.mesh)) },
      { name: 'tall.skeleton.json', mimeType: 'application/json', buffer: Buffer.from(skeletonToJson(tall.skeleton!)) },
    ]);
    await h.page.waitForFunction(() => window.__garmentFit.state().body?.name === 'tall');
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    await idle(h.page);
    const s = await hook(h.page, (g) => g.state());
    expect(s.body).toMatchObject({ name: 'tall', vertices: tall.mesh.positions.length / 3, joints: tall.skeleton!.names.length });
    expect(s.lastError).toBeNull();
    await h.page.screenshot({ path: join(OUT, 'files-obj-body.png') });
  });

  it('an OBJ body without its skeleton is refused with a message saying what is missing', async () => {
    await h.page.locator('#file-body').setInputFiles({ name: 'alone.obj', mimeType: 'text/plain', buffer: Buffer.from(writeObj(tall.mesh)) });
    await h.page.locator('#error').waitFor({ state: 'visible' });
    expect(await h.page.locator('#error-text').innerText()).toMatch(/alone\.obj.*skeleton/);
    expect((await hook(h.page, (g) => g.state())).body?.name).toBe('tall');
    await h.page.locator('#error-close').click();
  });

  it('an OBJ garment replaces the garment and is fitted; a garment in centimetres is converted', async () => {
    const dress = makeDemoDress(tall.mesh, { flareDegrees: 4, ruffleWaves: 0 });
    const cm = dress.positions.map((x) => x * 100);
    await h.page.locator('#file-garment').setInputFiles({ name: 'straight-cm.obj', mimeType: 'text/plain', buffer: Buffer.from(writeObj({ positions: cm, indices: dress.indices })) });
    await h.page.waitForFunction(() => window.__garmentFit.state().garment?.name === 'straight-cm');
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    await idle(h.page);
    const s = await hook(h.page, (g) => g.state());
    expect(s.garment?.vertices).toBe(dress.positions.length / 3);
    // Converted to metres: the fitted garment is body-sized.
    const result = (await hook(h.page, (g) => g.result()))!;
    let top = -Infinity;
    for (let i = 1; i < result.length; i += 3) top = Math.max(top, result[i]);
    expect(top).toBeGreaterThan(0.8);
    expect(top).toBeLessThan(2.2);
    expect(await h.page.locator('#inputs-info').innerText()).toMatch(/straight-cm\.obj.*centimetres/);
  });

  it('a garment that cannot be fitted is refused and the previous one comes back', async () => {
    const before = await hook(h.page, (g) => g.state());
    const dress = makeDemoDress(tall.mesh);
    const far = dress.positions.map((x, i) => (i % 3 === 0 ? x + 4 : x));
    await h.page.locator('#file-garment').setInputFiles({ name: 'far-away.obj', mimeType: 'text/plain', buffer: Buffer.from(writeObj({ positions: far, indices: dress.indices })) });
    await h.page.waitForFunction(() => /far-away/.test(document.getElementById('error-text')?.textContent ?? '') && !document.getElementById('error')!.hidden, null, { timeout: 30_000 });
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    await idle(h.page);
    await h.page.waitForFunction(() => window.__garmentFit.state().status === 'done');
    const after = await hook(h.page, (g) => g.state());
    expect(after.garment).toEqual(before.garment);
    expect(await h.page.locator('#error-text').innerText()).toMatch(/far-away.*previous/);
    await h.page.screenshot({ path: join(OUT, 'files-garment-refused.png') });
    await h.page.locator('#error-close').click();
  });

  it('files dropped on the view load (and a bad one dropped is refused)', async () => {
    const drop = (name: string, text: string, zone: string) =>
      h.page.evaluate(([name, text, zone]) => {
        const dt = new DataTransfer();
        dt.items.add(new File([text], name, { type: 'text/plain' }));
        const target = document.querySelector(`[data-drop="${zone}"]`)!;
        target.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
      }, [name, text, zone]);
    await drop('dropped-bad.obj', 'v 0 0 0\nf 1 2 3\n', 'garment');
    await h.page.waitForFunction(() => /dropped-bad\.obj/.test(document.getElementById('error-text')?.textContent ?? ''));
    await h.page.locator('#error-close').click();
    const dress = makeDemoDress(tall.mesh, { ruffleWaves: 6 });
    await drop('dropped.obj', writeObj({ positions: dress.positions, indices: dress.indices }), 'garment');
    await h.page.waitForFunction(() => window.__garmentFit.state().garment?.name === 'dropped');
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    await idle(h.page);
  });

  it('a saved project opens again with its edits', async () => {
    // One girth edit to carry over.
    await h.page.keyboard.press('g');
    const p = await h.page.evaluate(() => window.__garmentFit.frontPoint('garment', 1.1));
    await h.page.mouse.click(p!.x, p!.y);
    await h.page.waitForFunction(() => window.__garmentFit.state().girths.some((g) => g.garment_m !== null), null, { timeout: 20_000 });
    await h.page.locator('#girth-loosen').click();
    await idle(h.page);
    const before = await hook(h.page, (g) => g.state());
    const [download] = await Promise.all([h.page.waitForEvent('download'), h.page.locator('#save-project').click()]);
    const path = join(OUT, download.suggestedFilename());
    await download.saveAs(path);
    const text = readFileSync(path, 'utf8');
    expect(JSON.parse(text).format).toBe('garment-fit-project');
    // Start over from the demo, then open the project.
    h.page.once('dialog', (d) => void d.accept());
    await h.page.locator('#reset-demo').click();
    await h.page.waitForFunction(() => window.__garmentFit.state().garment?.name === 'Demo dress');
    await waitForStatus(h.page, ['done', 'error']);
    await idle(h.page);
    await h.page.locator('#file-project').setInputFiles(path);
    await h.page.waitForFunction((name) => window.__garmentFit.state().garment?.name === name, before.garment!.name);
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    await idle(h.page);
    const after = await hook(h.page, (g) => g.state());
    expect(after.body).toEqual(before.body);
    expect(after.garment).toEqual(before.garment);
    expect(after.girths.length).toBe(1);
    expect(after.girths[0].target_m).toBeCloseTo(before.girths[0].target_m!, 6);
  });

  it('regions save to JSON and load back; a regions file for another body is refused', async () => {
    await h.page.keyboard.press('r');
    const before = (await hook(h.page, (g) => g.regions()))!;
    const [download] = await Promise.all([h.page.waitForEvent('download'), h.page.locator('#regions-save').click()]);
    const path = join(OUT, 'regions.json');
    await download.saveAs(path);
    const json = JSON.parse(readFileSync(path, 'utf8'));
    expect(Object.keys(json.regions)).toEqual(['painted']);
    expect(json.regions.painted.vertices.length).toBe(json.regions.painted.t.length);
    // Load a changed copy: every region value halved.
    json.regions.painted.t = json.regions.painted.t.map((t: number) => t / 2);
    const halved = join(OUT, 'regions-halved.json');
    writeFileSync(halved, JSON.stringify(json));
    await h.page.locator('#file-regions').setInputFiles(halved);
    await h.page.waitForFunction(() => window.__garmentFit.state().history.undo === 'Load regions');
    await idle(h.page);
    const after = (await hook(h.page, (g) => g.regions()))!;
    const i = before.findIndex((t) => t > 0.5);
    expect(after[i]).toBeCloseTo(before[i] / 2, 3);
    await h.page.locator('#file-regions').setInputFiles({ name: 'wrong.json', mimeType: 'application/json', buffer: Buffer.from('{"regions":{"a":{"vertices":[99999999]}}}') });
    await h.page.locator('#error').waitFor({ state: 'visible' });
    expect(await h.page.locator('#error-text').innerText()).toMatch(/wrong\.json/);
    expect(h.consoleErrors).toEqual([]);
  });
});
