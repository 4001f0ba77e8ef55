// The demo dress's look (web/src/demo/fabric.ts, dress_glb.ts) and the viewer's GarmentLook
// (web/src/viewer/garment_look.ts), which moves the primitives of a loaded garment GLB to fit
// positions in place: in Node, on GLBs made here (no texture to decode for GLTFLoader there).
import { readFileSync } from 'node:fs';
import { deflateSync } from 'node:zlib';
import { Document, WebIO } from '@gltf-transform/core';
import { Vector3 } from 'three';
import { describe, expect, it } from 'vitest';
import { makeDemoDress } from '../../web/src/demo/dress';
import { demoDressGlb } from '../../web/src/demo/dress_glb';
import { encodePng, fabricPixels, FABRIC_COLOURS, FABRIC_SIZE } from '../../web/src/demo/fabric';
import { garmentGlbMaps, readGarmentDocument, writeGarmentGlb } from '../../web/src/io/garment_document';
import { readGltf } from '../../web/src/io/gltf';
import { writeObj } from '../../web/src/io/obj';
import { GarmentLook } from '../../web/src/viewer/garment_look';

const demo = new URL('../../public/demo/', import.meta.url);
const png = new Uint8Array(readFileSync(new URL('fabric_check.png', demo)));

describe('the demo fabric', () => {
  it('is the committed PNG, made again the same (scripts/demo/make_fabric_texture.ts)', () => {
    const again = encodePng(fabricPixels(), FABRIC_SIZE, FABRIC_SIZE, (raw) => deflateSync(raw, { level: 9 }));
    expect(Buffer.from(again).equals(Buffer.from(png))).toBe(true);
    expect(png.length).toBeLessThan(100_000);
  });

  it('is a check of blue and green, each a quarter of the repeat, their weave the other half', () => {
    const px = fabricPixels();
    let blue = 0, green = 0, mixed = 0;
    // Per 16 x 16 block (4 threads each way, one repeat of the twill): which colours its pixels come from.
    for (let by = 0; by < FABRIC_SIZE; by += 16) {
      for (let bx = 0; bx < FABRIC_SIZE; bx += 16) {
        let b = 0, g = 0;
        for (let y = by; y < by + 16; y++) {
          for (let x = bx; x < bx + 16; x++) {
            const o = 3 * (y * FABRIC_SIZE + x);
            if (px[o + 2] > px[o + 1]) b++;
            else g++;
          }
        }
        if (g === 0) blue++;
        else if (b === 0) green++;
        else mixed++;
      }
    }
    const n = (FABRIC_SIZE / 16) ** 2;
    expect(blue / n).toBeCloseTo(0.25, 1);
    expect(green / n).toBeCloseTo(0.25, 1);
    expect(mixed / n).toBeCloseTo(0.5, 1);
    expect(FABRIC_COLOURS.blue[2]).toBeGreaterThan(FABRIC_COLOURS.blue[1]);
  });
});

describe('the demo dress as a GLB', () => {
  const body = readGltf(readFileSync(new URL('average.glb', demo)), 'average.glb').mesh;
  const dress = makeDemoDress(body);

  it('has one primitive with POSITION, NORMAL, TEXCOORD_0 and the fabric as its base colour; UVs split at the back', async () => {
    const glb = await demoDressGlb(dress, png);
    expect(glb.length).toBeLessThan(300_000);
    const doc = await new WebIO().readBinary(glb);
    const prims = doc.getRoot().listMeshes().flatMap((m) => m.listPrimitives());
    expect(prims).toHaveLength(1);
    const [prim] = prims;
    expect(prim.listSemantics().sort()).toEqual(['NORMAL', 'POSITION', 'TEXCOORD_0']);
    const texture = prim.getMaterial()!.getBaseColorTexture()!;
    expect(Buffer.from(texture.getImage()!).equals(Buffer.from(png))).toBe(true);
    expect(prim.getMaterial()!.getMetallicFactor()).toBe(0);
    const { rings, segments } = dress.info;
    const pos = prim.getAttribute('POSITION')!, uv = prim.getAttribute('TEXCOORD_0')!;
    expect(pos.getCount()).toBe(rings * (segments + 1));
    // Ring 0: the first and the last column are the same point at the back (z below the centre),
    // one with u = 0, the other with u = the repeats around; u grows round the body, v down it.
    const p0 = pos.getElement(0, []), pEnd = pos.getElement(segments, []);
    expect(p0).toEqual(pEnd);
    const u0 = uv.getElement(0, [])[0], uEnd = uv.getElement(segments, [])[0];
    expect(u0).toBe(0);
    expect(Number.isInteger(uEnd) && uEnd > 5).toBe(true);
    const front = pos.getElement(segments / 2, []);
    expect(front[2]).toBeGreaterThan(p0[2]);
    expect(uv.getElement(segments + 1, [])[1]).toBeGreaterThan(uv.getElement(0, [])[1]);
  });

  it('reads as a garment document whose fit mesh is the dress, seam vertices at one place', async () => {
    const g = await readGarmentDocument('demo dress.glb', await demoDressGlb(dress, png));
    expect(g.format).toBe('gltf');
    expect(g.mesh.positions.length / 3).toBe(dress.info.rings * (dress.info.segments + 1));
    expect(g.mesh.indices.length).toBe(dress.indices.length);
    const maps = garmentGlbMaps(g);
    expect(maps).toHaveLength(1);
  });
});

// Two primitives of one mesh under a node turned, moved and scaled, and a third primitive in a
// second mesh under another node: a square of two triangles each, UVs split along the middle.
async function twoNodeGlb(): Promise<Uint8Array> {
  const doc = new Document();
  const buffer = doc.createBuffer();
  const square = (x0: number) => doc.createPrimitive()
    .setAttribute('POSITION', doc.createAccessor().setType('VEC3').setBuffer(buffer).setArray(new Float32Array([x0, 0, 0, x0 + 1, 0, 0, x0 + 1, 1, 0, x0, 1, 0])))
    .setAttribute('NORMAL', doc.createAccessor().setType('VEC3').setBuffer(buffer).setArray(new Float32Array([0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1])))
    .setAttribute('TEXCOORD_0', doc.createAccessor().setType('VEC2').setBuffer(buffer).setArray(new Float32Array([0, 0, 1, 0, 1, 1, 0, 1])))
    .setIndices(doc.createAccessor().setType('SCALAR').setBuffer(buffer).setArray(new Uint16Array([0, 1, 2, 0, 2, 3])))
    .setMaterial(doc.createMaterial(`m${x0}`).setBaseColorFactor([0.8, 0.2, 0.2, 1]));
  const a = doc.createMesh('a').addPrimitive(square(0)).addPrimitive(square(1));
  const b = doc.createMesh('b').addPrimitive(square(3));
  const s = Math.SQRT1_2;
  const nodeA = doc.createNode('a').setMesh(a).setTranslation([0.5, 1, -0.25]).setRotation([0, s, 0, s]).setScale([2, 2, 2]);
  const nodeB = doc.createNode('b').setMesh(b).setTranslation([0, 0.2, 0]);
  doc.createScene().addChild(nodeA).addChild(doc.createNode('parent').setTranslation([0, 0, 1]).addChild(nodeB));
  return new WebIO().writeBinary(doc);
}

describe('GarmentLook', () => {
  it('puts every primitive at the fit positions (node transforms undone), normals the same across seams', async () => {
    const g = await readGarmentDocument('squares.glb', await twoNodeGlb());
    const maps = garmentGlbMaps(g);
    expect(maps).toHaveLength(3);
    const glb = await writeGarmentGlb(g, g.mesh.positions);
    const look = await GarmentLook.load(glb, maps, { fitMesh: g.mesh, untexturedColor: '#3567d4' });
    expect(look.textured).toBe(false);
    // A "fit": every vertex moved by a smooth field.
    const fitted = g.mesh.positions.map((x, i) => x + 0.1 * Math.sin(3 * x + i % 3));
    look.setPositions(fitted);
    look.root.updateMatrixWorld(true);
    const v = new Vector3();
    let checked = 0;
    look.root.traverse((o) => {
      const mesh = o as import('three').Mesh;
      if (!mesh.isMesh) return;
      const p = mesh.geometry.getAttribute('position');
      const map = maps.find((m) => m.fitVertex.length === p.count && [...m.fitVertex].every((f, i) => {
        v.fromBufferAttribute(p, i).applyMatrix4(mesh.matrixWorld);
        return Math.hypot(v.x - fitted[3 * f], v.y - fitted[3 * f + 1], v.z - fitted[3 * f + 2]) < 1e-5;
      }));
      expect(map).toBeDefined();
      checked++;
    });
    expect(checked).toBe(3);
    // Primitives 0 and 1 of mesh a meet along x = 1 (their own space): one normal there.
    const meshes: import('three').Mesh[] = [];
    look.root.traverse((o) => { if ((o as import('three').Mesh).isMesh) meshes.push(o as import('three').Mesh); });
    const n = (m: import('three').Mesh, i: number) => new Vector3().fromBufferAttribute(m.geometry.getAttribute('normal'), i).transformDirection(m.matrixWorld);
    const [m0, m1] = meshes;
    expect(n(m0, 1).distanceTo(n(m1, 0))).toBeLessThan(1e-5);
    expect(n(m0, 2).distanceTo(n(m1, 3))).toBeLessThan(1e-5);
    // The untextured colour is the garment colour, and follows it.
    look.setUntexturedColor('#2f7d5b');
    expect((m0.material as import('three').MeshStandardMaterial).color.getHexString()).toBe('2f7d5b');
    look.dispose();
  });

  it('draws a plain OBJ garment (no material) in the garment colour, as cloth (not metal), normals outwards', async () => {
    const body = readGltf(readFileSync(new URL('average.glb', demo)), 'average.glb').mesh;
    const g = await readGarmentDocument('plain.obj', writeObj(makeDemoDress(body)));
    const look = await GarmentLook.load(await writeGarmentGlb(g, g.mesh.positions), garmentGlbMaps(g), { fitMesh: g.mesh, untexturedColor: '#3567d4' });
    look.setPositions(g.mesh.positions);
    const mesh = look.root.getObjectByProperty('isMesh', true) as import('three').Mesh;
    const m = mesh.material as import('three').MeshStandardMaterial;
    expect(m.metalness).toBe(0);
    expect(m.color.getHexString()).toBe('3567d4');
    const n = mesh.geometry.getAttribute('normal'), p = mesh.geometry.getAttribute('position');
    let outward = 0;
    for (let i = 0; i < p.count; i++) if (n.getX(i) * p.getX(i) + n.getZ(i) * p.getZ(i) > 0) outward++;
    expect(outward / p.count).toBeGreaterThan(0.95);
  });

  it('draws a garment in another unit at its size in metres', async () => {
    const g = await readGarmentDocument('squares.glb', await twoNodeGlb());
    const look = await GarmentLook.load(await writeGarmentGlb(g, g.mesh.positions), garmentGlbMaps(g), { fitMesh: g.mesh, untexturedColor: '#fff', unitScale: 0.01 });
    const metres = g.mesh.positions.map((x) => x * 0.01);
    look.setPositions(metres);
    look.root.updateMatrixWorld(true);
    const mesh = look.root.getObjectByProperty('isMesh', true) as import('three').Mesh;
    const map = garmentGlbMaps(g)[0];
    const p = new Vector3().fromBufferAttribute(mesh.geometry.getAttribute('position'), 0).applyMatrix4(mesh.matrixWorld);
    const f = map.fitVertex[0];
    expect(p.distanceTo(new Vector3(metres[3 * f], metres[3 * f + 1], metres[3 * f + 2]))).toBeLessThan(1e-7);
  });
});
