// A shop's textured product through the whole fit: the CLI and the library write the fitted GLB
// with the product's primitives, UVs, colours, materials, textures and extensions as they were,
// and the look changes nothing in the fit (the same garment without UVs fits to the same place).
import { spawnSync } from 'node:child_process';
import { copyFileSync, mkdirSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { validateBytes } from 'gltf-validator';
import { beforeAll, describe, expect, it } from 'vitest';
import { fitGarment } from '../../web/src/lib/node';
import { readGarmentDocument } from '../../web/src/io/garment_document';
import { parseObj, writeObj } from '../../web/src/io/obj';
import { skeletonToJson } from '../../web/src/io/skeleton';
import { CHECK_PNG, readGlbParts, texturedTube } from '../unit/textured_garment';
import { cylinderBody, cylinderGarment, spineSkeleton } from './fixtures';

const BIN = new URL('../../web/bin/garment-fit.mjs', import.meta.url).pathname;
const RINGS = 31, SEGMENTS = 40;
let dir: string;
let product: Awaited<ReturnType<typeof texturedTube>>;

function run(...args: string[]) {
  const r = spawnSync(process.execPath, [BIN, 'fit', '--body', join(dir, 'body.obj'), '--body-skeleton', join(dir, 'body.json'), ...args], { encoding: 'utf8', timeout: 90_000 });
  return { code: r.status, stderr: r.stderr };
}

beforeAll(async () => {
  dir = mkdtempSync(join(tmpdir(), 'gf-look-'));
  writeFileSync(join(dir, 'body.obj'), writeObj(cylinderBody(), 'body'));
  writeFileSync(join(dir, 'body.json'), skeletonToJson(spineSkeleton()));
  product = await texturedTube(cylinderGarment(() => 0.16), RINGS, SEGMENTS);
  writeFileSync(join(dir, 'coat.glb'), product.glb);
  // The same garment without its look: the tube with the positions the GLB holds.
  const g = await readGarmentDocument('coat.glb', product.glb);
  const tube = cylinderGarment(() => 0.16);
  const positions = new Float64Array(tube.positions.length);
  product.tubeVertex.forEach((v, i) => positions.set(g.mesh.positions.subarray(3 * i, 3 * i + 3), 3 * v));
  writeFileSync(join(dir, 'plain.obj'), writeObj({ ...tube, positions }, 'plain'));
  // An OBJ product with an MTL and a texture in a folder of its own.
  mkdirSync(join(dir, 'obj/tex'), { recursive: true });
  const uvLines: string[] = [];
  const faces: string[] = [];
  for (let i = 0; i < RINGS; i++) for (let k = 0; k < SEGMENTS; k++) uvLines.push(`vt ${k / SEGMENTS} ${i / (RINGS - 1)}`);
  for (let t = 0; t < tube.indices.length; t += 3) faces.push(`f ${[0, 1, 2].map((c) => `${tube.indices[t + c] + 1}/${tube.indices[t + c] + 1}`).join(' ')}`);
  const vLines = writeObj({ ...tube, positions }).split('\n').filter((l) => l.startsWith('v '));
  writeFileSync(join(dir, 'obj/coat.obj'), ['mtllib coat.mtl', ...vLines, ...uvLines, 'usemtl fabric', ...faces, ''].join('\n'));
  writeFileSync(join(dir, 'obj/coat.mtl'), 'newmtl fabric\nKd 0.9 0.9 0.9\nmap_Kd tex/check.png\n');
  writeFileSync(join(dir, 'obj/tex/check.png'), CHECK_PNG);
});

async function expectLookKept(glb: Uint8Array) {
  const report = await validateBytes(glb, { maxIssues: 50 });
  expect(report.issues.messages.filter((m) => m.severity === 0)).toEqual([]);
  const a = await readGlbParts(product.glb), b = await readGlbParts(glb);
  expect(b.primitives.length).toBe(2);
  a.primitives.forEach((pa, i) => {
    for (const s of ['TEXCOORD_0', 'COLOR_0']) expect(Array.from(b.primitives[i].getAttribute(s)!.getArray()!), s).toEqual(Array.from(pa.getAttribute(s)!.getArray()!));
  });
  expect(b.materials).toEqual(a.materials);
  expect(b.textures).toEqual(a.textures);
  expect(b.images).toEqual([CHECK_PNG]);
  return b;
}

describe('a textured product GLB', () => {
  it('fitted by the CLI keeps its look, and fits as the same garment without it', async () => {
    const out = join(dir, 'fitted.glb'), report = join(dir, 'fitted.json');
    const r = run('--garment', join(dir, 'coat.glb'), '--out', out, '--report', report);
    expect(r.code, r.stderr).toBe(0);
    await expectLookKept(new Uint8Array(readFileSync(out)));
    const rep = JSON.parse(readFileSync(report, 'utf8'));
    expect(rep.counts.garment_primitives).toBe(2);
    // The UV seam and the seam between the primitives are welded for the fit: every copy goes.
    expect(rep.counts.seams_welded).toBe(product.tubeVertex.length - RINGS * SEGMENTS);
    const plainOut = join(dir, 'plain_fitted.obj');
    expect(run('--garment', join(dir, 'plain.obj'), '--out', plainOut).code).toBe(0);
    const plain = parseObj(readFileSync(plainOut), 'plain_fitted.obj').positions;
    const fitted = (await readGarmentDocument('fitted.glb', new Uint8Array(readFileSync(out)))).mesh.positions;
    let worst = 0;
    product.tubeVertex.forEach((v, i) => { for (let k = 0; k < 3; k++) worst = Math.max(worst, Math.abs(fitted[3 * i + k] - plain[3 * v + k])); });
    // Float32 in the GLB: the same fit to its precision.
    expect(worst).toBeLessThan(1e-6);
  });

  it('fitted by the library comes back as a GLB with its look', async () => {
    const r = await fitGarment(new Uint8Array(product.glb), join(dir, 'body.obj'), { bodySkeleton: join(dir, 'body.json'), garmentSkeleton: 'body', glb: true });
    await expectLookKept(r.glb!);
    expect(r.report.counts.garment_primitives).toBe(2);
  });
});

describe('an OBJ product with an MTL and a texture', () => {
  it('written as OBJ to another folder keeps its lines and takes its MTL and texture along', () => {
    const out = join(dir, 'out/coat_fitted.obj');
    const r = run('--garment', join(dir, 'obj/coat.obj'), '--out', out);
    expect(r.code, r.stderr).toBe(0);
    const src = readFileSync(join(dir, 'obj/coat.obj'), 'utf8').split('\n'), got = readFileSync(out, 'utf8').split('\n');
    const kept = (l: string) => !l.startsWith('v ');
    expect(got.filter(kept)).toEqual(src.filter(kept));
    expect(got.filter((l) => l.startsWith('v ')).length).toBe(src.filter((l) => l.startsWith('v ')).length);
    expect(readFileSync(join(dir, 'out/coat.mtl'), 'utf8')).toBe(readFileSync(join(dir, 'obj/coat.mtl'), 'utf8'));
    expect(new Uint8Array(readFileSync(join(dir, 'out/tex/check.png')))).toEqual(CHECK_PNG);
  });

  it('written as GLB gets its MTL colour and texture as a glTF material', async () => {
    const out = join(dir, 'coat_obj.glb');
    const r = run('--garment', join(dir, 'obj/coat.obj'), '--out', out);
    expect(r.code, r.stderr).toBe(0);
    const glb = new Uint8Array(readFileSync(out));
    const report = await validateBytes(glb, { maxIssues: 50 });
    expect(report.issues.numErrors).toBe(0);
    const b = await readGlbParts(glb);
    expect(b.materials!.map((m: { name?: string }) => m.name)).toEqual(['fabric']);
    expect(b.images).toEqual([CHECK_PNG]);
    expect(b.primitives[0].getAttribute('TEXCOORD_0')).toBeTruthy();
  });

  it('without its texture still fits, and says so in one line', () => {
    const lone = join(dir, 'lone');
    mkdirSync(lone, { recursive: true });
    copyFileSync(join(dir, 'obj/coat.obj'), join(lone, 'coat.obj'));
    copyFileSync(join(dir, 'obj/coat.mtl'), join(lone, 'coat.mtl'));
    const r = run('--garment', join(lone, 'coat.obj'), '--out', join(lone, 'fitted.glb'));
    expect(r.code, r.stderr).toBe(0);
    expect(r.stderr).toMatch(/note: garment coat\.obj: texture tex\/check\.png not given; left out/);
  });
});

describe('a messy product mesh', () => {
  it('with repeated and zero-area faces and loose vertices fits as the clean one, keeping its vertices', () => {
    const tube = cylinderGarment(() => 0.16);
    const n = tube.positions.length / 3, m = tube.indices.length / 3;
    // 50 faces given twice (one of them turned over), a face with a repeated corner, two loose vertices.
    const extra: number[] = [];
    for (let t = 0; t < 50; t++) extra.push(...(t === 7 ? [tube.indices[3 * t], tube.indices[3 * t + 2], tube.indices[3 * t + 1]] : tube.indices.subarray(3 * t, 3 * t + 3)));
    extra.push(tube.indices[0], tube.indices[0], tube.indices[1]);
    const positions = Float64Array.from([...tube.positions, 0, 0.5, 0.3, 4, 4, 4]);
    const messy = { positions, indices: Uint32Array.from([...tube.indices, ...extra]) };
    writeFileSync(join(dir, 'messy.obj'), writeObj(messy, 'messy'));
    writeFileSync(join(dir, 'clean.obj'), writeObj(tube, 'clean'));
    const r = run('--garment', join(dir, 'messy.obj'), '--out', join(dir, 'messy_fitted.obj'));
    expect(r.code, r.stderr).toBe(0);
    expect(r.stderr).toMatch(/50 repeated faces and 1 zero-area face left out of the fit/);
    expect(r.stderr).toMatch(/2 vertices used by no face moved with the nearest fitted one/);
    expect(r.stderr).not.toMatch(/decimetres|centimetres/);
    expect(run('--garment', join(dir, 'clean.obj'), '--out', join(dir, 'clean_fitted.obj')).code).toBe(0);
    const a = parseObj(readFileSync(join(dir, 'messy_fitted.obj')), 'a.obj'), b = parseObj(readFileSync(join(dir, 'clean_fitted.obj')), 'b.obj');
    expect(a.positions.length / 3).toBe(n + 2);
    expect(a.indices.length / 3).toBe(m + 51);
    let worst = 0;
    for (let i = 0; i < 3 * n; i++) worst = Math.max(worst, Math.abs(a.positions[i] - b.positions[i]));
    expect(worst).toBeLessThan(1e-9);
    // The loose vertex far off moved as its nearest vertex did.
    expect(Number.isFinite(a.positions[3 * (n + 1)])).toBe(true);
  });
});
