// Loading the user's own files: an OBJ body with its skeleton JSON, an OBJ garment, a saved
// project, regions JSON, a textured GLB garment of two primitives; bad ones are refused with a
// message and the work stays.
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { Document, WebIO, type Primitive } from '@gltf-transform/core';
import validator from 'gltf-validator';
import { makeDemoDress } from '../../web/src/demo/dress';
import { demoDressGlb } from '../../web/src/demo/dress_glb';
import { readGltf } from '../../web/src/io/gltf';
import { writeObj } from '../../web/src/io/obj';
import { skeletonToJson } from '../../web/src/io/skeleton';
import { countPngPixels, hook, hueShare, idle, OUT, ROOT, startHarness, waitForStatus, type Harness } from './harness';

let h: Harness;
const tall = readGltf(readFileSync(join(ROOT, 'public', 'demo', 'male_tall.glb')), 'male_tall.glb');

beforeAll(async () => {
  h = await startHarness();
  await h.page.goto(h.appUrl);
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
    await h.page.locator('#error-close').click();
  });

  it('a textured GLB garment of two primitives shows its look, and the GLB export keeps it (what is shown is what is written)', async () => {
    await h.page.keyboard.press('v'); // the view tool: the garment shown (the regions tool hides it)
    const input = await twoPartDress();
    await h.page.locator('#file-garment').setInputFiles({ name: 'two-part.glb', mimeType: 'model/gltf-binary', buffer: Buffer.from(input) });
    await h.page.waitForFunction(() => window.__garmentFit.state().garment?.name === 'two-part' || !document.getElementById('error')!.hidden);
    expect(await h.page.locator('#error').isVisible() ? await h.page.locator('#error-text').innerText() : '').toBe('');
    expect(await waitForStatus(h.page, ['done', 'error'])).toBe('done');
    await idle(h.page);
    await h.page.waitForFunction(() => window.__garmentFit.state().garmentLook === 'textured');
    const shot = await h.page.locator('canvas').screenshot({ path: join(OUT, 'files-two-part.png') });
    // The bodice in the check, the skirt in its own material's purple (not the garment blue).
    const px = await countPngPixels(h.page, shot);
    expect(px.fabric.teal).toBeGreaterThan(0.002 * px.width * px.height);
    expect(await hueShare(h.page, shot, 270, 310)).toBeGreaterThan(0.01);
    const shown = (await hook(h.page, (g) => g.shownLook()))!;
    expect(shown.map((p) => `${p.mesh}/${p.primitive}`).sort()).toEqual(['0/0', '0/1']);

    const exported = await hook(h.page, (g) => g.exportFile('glb'));
    const glb = new Uint8Array(Buffer.from(exported.base64, 'base64'));
    writeFileSync(join(OUT, 'files-two-part-fitted.glb'), glb);
    const report = await validator.validateBytes(glb, { uri: 'two-part-fitted.glb' });
    expect(report.issues.numErrors).toBe(0);
    const [a, b] = await Promise.all([input, glb].map((x) => new WebIO().readBinary(x)));
    const prims = (d: Document) => d.getRoot().listMeshes().flatMap((m) => m.listPrimitives());
    const pa = prims(a), pb = prims(b);
    expect(pb).toHaveLength(2);
    const node = b.getRoot().listNodes().find((n) => n.getMesh())!;
    const world = node.getWorldMatrix();
    pb.forEach((p: Primitive, k) => {
      const q = pa[k];
      // Rigged on a skinned body: JOINTS_0 and WEIGHTS_0 added, positions in the skin's bind space (the node's transform is not applied to a skinned mesh).
      const rigged = !!p.getAttribute('JOINTS_0');
      expect(p.listSemantics().filter((x) => !/^(JOINTS|WEIGHTS)_0$/.test(x)).sort()).toEqual(q.listSemantics().sort());
      expect(Array.from(p.getAttribute('TEXCOORD_0')!.getArray()!)).toEqual(Array.from(q.getAttribute('TEXCOORD_0')!.getArray()!));
      expect(p.getMaterial()?.getName()).toBe(q.getMaterial()?.getName());
      expect(p.getMaterial()?.getBaseColorFactor()).toEqual(q.getMaterial()?.getBaseColorFactor());
      const ti = p.getMaterial()?.getBaseColorTexture()?.getImage(), qi = q.getMaterial()?.getBaseColorTexture()?.getImage();
      expect(!!ti).toBe(!!qi);
      if (ti) expect(Buffer.from(ti).equals(Buffer.from(qi!))).toBe(true);
      // The written positions, through their node, are the ones drawn.
      const drawn = shown.find((s) => s.mesh === 0 && s.primitive === k)!.positions;
      const pos = p.getAttribute('POSITION')!.getArray()!;
      let worst = 0;
      for (let i = 0; i < pos.length; i += 3) {
        for (let r = 0; r < 3; r++) {
          const w = rigged ? pos[i + r] : world[r] * pos[i] + world[4 + r] * pos[i + 1] + world[8 + r] * pos[i + 2] + world[12 + r];
          worst = Math.max(worst, Math.abs(w - drawn[i + r]));
        }
      }
      expect(worst).toBeLessThan(1e-5);
    });
    expect(h.consoleErrors).toEqual([]);
  });
});

// A product file as shops have them: the demo dress drafted on the tall body in two primitives,
// the bodice in the woven check and the skirt in a plain colour (each with its own vertices, so
// they meet at a seam), UVs split at the back, under a node moved up by 0.3 m.
async function twoPartDress(): Promise<Uint8Array> {
  const png = new Uint8Array(readFileSync(join(ROOT, 'public', 'demo', 'fabric_check.png')));
  const doc = await new WebIO().readBinary(await demoDressGlb(makeDemoDress(tall.mesh), png));
  const [prim] = doc.getRoot().listMeshes()[0].listPrimitives();
  const pos = prim.getAttribute('POSITION')!.getArray()!, nrm = prim.getAttribute('NORMAL')!.getArray()!, uv = prim.getAttribute('TEXCOORD_0')!.getArray()!;
  const tris = prim.getIndices()!.getArray()!;
  const out = new Document();
  const buffer = out.createBuffer();
  const fabric = out.createTexture('fabric').setImage(png).setMimeType('image/png');
  const materials = [
    out.createMaterial('bodice').setBaseColorTexture(fabric).setMetallicFactor(0),
    out.createMaterial('skirt').setBaseColorFactor([0.55, 0.2, 0.65, 1]).setMetallicFactor(0).setRoughnessFactor(0.8),
  ];
  const half = 6 * Math.floor(tris.length / 12);
  const mesh = out.createMesh('two-part dress');
  [tris.subarray(0, half), tris.subarray(half)].forEach((t, k) => {
    const remap = new Map<number, number>();
    const p: number[] = [], n: number[] = [], u: number[] = [];
    const idx = Array.from(t as ArrayLike<number>, (v: number) => {
      let w = remap.get(v);
      if (w === undefined) {
        remap.set(v, (w = remap.size));
        p.push(pos[3 * v], pos[3 * v + 1] - 0.3, pos[3 * v + 2]);
        n.push(nrm[3 * v], nrm[3 * v + 1], nrm[3 * v + 2]);
        u.push(uv[2 * v], uv[2 * v + 1]);
      }
      return w;
    });
    mesh.addPrimitive(out.createPrimitive()
      .setAttribute('POSITION', out.createAccessor().setType('VEC3').setArray(new Float32Array(p)).setBuffer(buffer))
      .setAttribute('NORMAL', out.createAccessor().setType('VEC3').setArray(new Float32Array(n)).setBuffer(buffer))
      .setAttribute('TEXCOORD_0', out.createAccessor().setType('VEC2').setArray(new Float32Array(u)).setBuffer(buffer))
      .setIndices(out.createAccessor().setType('SCALAR').setArray(new Uint32Array(idx)).setBuffer(buffer))
      .setMaterial(materials[k]));
  });
  out.createScene().addChild(out.createNode('dress').setMesh(mesh).setTranslation([0, 0.3, 0]));
  return new WebIO().writeBinary(out);
}
