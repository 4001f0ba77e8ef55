// The garment's look through read and write: a textured product GLB (two primitives, a UV seam,
// a node transform, extensions) and an OBJ with an MTL and a texture come back with every
// attribute but POSITION, NORMAL and TANGENT, and every material, texture and image, as given.
import { Document, NodeIO } from '@gltf-transform/core';
import { KHRONOS_EXTENSIONS } from '@gltf-transform/extensions';
import { validateBytes } from 'gltf-validator';
import { describe, expect, it } from 'vitest';
import { garmentGlbMaps, readGarmentDocument, writeGarmentGlb } from '../../web/src/io/garment_document';
import { garmentSkin } from '../../web/src/io/garment_rig';
import { parseObj, replaceObjPositions } from '../../web/src/io/obj';
import { readGltf } from '../../web/src/io/gltf';
import { checkMesh } from '../../web/src/io/mesh_check';
import { cylinderGarment } from '../wasm/fixtures';
import { CHECK_PNG, readGlbParts, texturedTube } from './textured_garment';
import { expectInputError } from './expect_input_error';

const RINGS = 31, SEGMENTS = 40;

async function errorsOf(glb: Uint8Array): Promise<string[]> {
  const report = await validateBytes(glb, { maxIssues: 50 });
  return report.issues.messages.filter((m) => m.severity === 0).map((m) => `${m.code} ${m.pointer ?? ''} ${m.message}`);
}

/** The same positions moved: y scaled, so every attribute that follows the shape changes. */
function moved(p: Float64Array): Float64Array {
  return p.map((x, i) => (i % 3 === 1 ? x * 1.1 : x * 0.95));
}

describe('a textured GLB garment', () => {
  it('reads all primitives into one fit mesh in world space', async () => {
    const tube = cylinderGarment(() => 0.16);
    const t = await texturedTube(tube, RINGS, SEGMENTS);
    const g = await readGarmentDocument('coat.glb', t.glb);
    expect(g.primitives).toBe(2);
    expect(g.notes).toEqual([]);
    expect(g.mesh.positions.length / 3).toBe(t.tubeVertex.length);
    expect(g.mesh.pieces?.length).toBe(2);
    // The node's translation is applied: each fit vertex is where its tube vertex is.
    let worst = 0;
    t.tubeVertex.forEach((v, i) => { for (let k = 0; k < 3; k++) worst = Math.max(worst, Math.abs(g.mesh.positions[3 * i + k] - tube.positions[3 * v + k])); });
    expect(worst).toBeLessThan(1e-6);
    expect(garmentGlbMaps(g).map((m) => m.fitVertex.length)).toEqual([(RINGS >> 1) + 1, RINGS - (RINGS >> 1)].map((r) => r * (SEGMENTS + 1)));
  });

  it('writes the fitted positions with every other attribute, material, texture and image unchanged', async () => {
    const t = await texturedTube(cylinderGarment(() => 0.16), RINGS, SEGMENTS);
    const g = await readGarmentDocument('coat.glb', t.glb);
    const fitted = moved(g.mesh.positions);
    const out = await writeGarmentGlb(g, fitted);
    expect(await errorsOf(out)).toEqual([]);
    const a = await readGlbParts(t.glb), b = await readGlbParts(out);
    expect(b.primitives.length).toBe(a.primitives.length);
    a.primitives.forEach((pa, i) => {
      const pb = b.primitives[i];
      expect(pb.listSemantics().sort()).toEqual(pa.listSemantics().sort());
      for (const s of pa.listSemantics()) {
        if (s === 'POSITION' || s === 'NORMAL' || s === 'TANGENT') continue;
        expect(Array.from(pb.getAttribute(s)!.getArray()!), s).toEqual(Array.from(pa.getAttribute(s)!.getArray()!));
      }
      expect(Array.from(pb.getIndices()!.getArray()!)).toEqual(Array.from(pa.getIndices()!.getArray()!));
      expect(pb.getMaterial()!.getName()).toBe(pa.getMaterial()!.getName());
    });
    expect(b.materials).toEqual(a.materials);
    expect(b.textures).toEqual(a.textures);
    expect(b.samplers).toEqual(a.samplers);
    expect(b.extensionsUsed.sort()).toEqual(['KHR_materials_sheen', 'KHR_texture_transform']);
    expect(b.images).toEqual([CHECK_PNG]);
    // Positions: the fitted ones, in the node's frame (the node keeps its translation).
    const back = await readGarmentDocument('out.glb', out);
    let worst = 0;
    for (let i = 0; i < fitted.length; i++) worst = Math.max(worst, Math.abs(back.mesh.positions[i] - fitted[i]));
    expect(worst).toBeLessThan(1e-6);
    expect(Array.from(b.doc.getRoot().listNodes()[0].getTranslation())).toEqual([0, 0.125, 0]);
  });

  it('recomputes normals and tangents where the file has them, smooth across the UV seam', async () => {
    const t = await texturedTube(cylinderGarment(() => 0.16), RINGS, SEGMENTS);
    // Add NORMAL and TANGENT to the product (zeros: any value the writer keeps would show).
    const io = new NodeIO().registerExtensions(KHRONOS_EXTENSIONS);
    const doc = await io.readBinary(t.glb);
    for (const p of doc.getRoot().listMeshes()[0].listPrimitives()) {
      const n = p.getAttribute('POSITION')!.getCount();
      p.setAttribute('NORMAL', doc.createAccessor().setType('VEC3').setArray(new Float32Array(3 * n)));
      p.setAttribute('TANGENT', doc.createAccessor().setType('VEC4').setArray(new Float32Array(4 * n)));
    }
    const g = await readGarmentDocument('coat.glb', await io.writeBinary(doc));
    const out = await readGlbParts(await writeGarmentGlb(g, g.mesh.positions));
    const prim = out.primitives[0];
    const pos = prim.getAttribute('POSITION')!, nor = prim.getAttribute('NORMAL')!, tan = prim.getAttribute('TANGENT')!;
    const p = [0, 0, 0], n = [0, 0, 0], q = [0, 0, 0, 0];
    let worstRadial = 0, worstTangent = 0;
    for (let i = 0; i < pos.getCount(); i++) {
      pos.getElement(i, p); nor.getElement(i, n); tan.getElement(i, q);
      const r = Math.hypot(p[0], p[2]);
      // Outward radial normals on the tube (the ring's top and bottom edge lean a little).
      worstRadial = Math.max(worstRadial, Math.abs(Math.abs((n[0] * p[0] + n[2] * p[2]) / r) - 1));
      worstTangent = Math.max(worstTangent, Math.abs(q[0] * n[0] + q[1] * n[1] + q[2] * n[2]), Math.abs(Math.hypot(q[0], q[1], q[2]) - 1));
      expect(Math.abs(q[3])).toBe(1);
    }
    expect(worstRadial).toBeLessThan(0.02);
    expect(worstTangent).toBeLessThan(1e-5);
    // The two copies of a seam vertex get the same normal.
    const k0 = [0, 0, 0], kS = [0, 0, 0];
    nor.getElement(5 * (SEGMENTS + 1), k0); nor.getElement(5 * (SEGMENTS + 1) + SEGMENTS, kS);
    expect(Math.hypot(k0[0] - kS[0], k0[1] - kS[1], k0[2] - kS[2])).toBeLessThan(1e-6);
  });

  it('adds the body\'s rig through the Skin API and keeps the look', async () => {
    const t = await texturedTube(cylinderGarment(() => 0.16), RINGS, SEGMENTS);
    const g = await readGarmentDocument('coat.glb', t.glb);
    const n = g.mesh.positions.length / 3;
    const skeleton = { names: ['hips', 'spine'], parents: Int32Array.from([-1, 0]), heads: Float64Array.from([0, 0.1, 0, 0, 0.5, 0]), tails: Float64Array.from([0, 0.5, 0, 0, 0.9, 0]) };
    const joints = new Uint16Array(4 * n), weights = new Float32Array(4 * n);
    for (let v = 0; v < n; v++) { joints[4 * v] = g.mesh.positions[3 * v + 1] > 0.5 ? 1 : 0; weights[4 * v] = 1; }
    const out = await writeGarmentGlb(g, g.mesh.positions, { skin: garmentSkin(skeleton, joints, weights) });
    expect(await errorsOf(out)).toEqual([]);
    const b = await readGlbParts(out), a = await readGlbParts(t.glb);
    expect(b.doc.getRoot().listSkins()[0].listJoints().map((j) => j.getName())).toEqual(['hips', 'spine']);
    expect(b.primitives[0].getAttribute('WEIGHTS_0')).toBeTruthy();
    expect(Array.from(b.primitives[1].getAttribute('TEXCOORD_0')!.getArray()!)).toEqual(Array.from(a.primitives[1].getAttribute('TEXCOORD_0')!.getArray()!));
    expect(b.images).toEqual([CHECK_PNG]);
    // glTF ignores a skinned node's transform: the positions are written in world space.
    const back = await readGarmentDocument('rigged.glb', out);
    expect(Math.abs(back.mesh.positions[1] - g.mesh.positions[1])).toBeLessThan(1e-6);
  });
});

describe('a .gltf with external files', () => {
  async function gltfWithFiles() {
    const t = await texturedTube(cylinderGarment(() => 0.16), RINGS, SEGMENTS);
    const io = new NodeIO().registerExtensions(KHRONOS_EXTENSIONS);
    const doc = await io.readBinary(t.glb);
    doc.getRoot().listBuffers()[0].setURI('coat.bin');
    doc.getRoot().listTextures()[0].setURI('check.png');
    const { json, resources } = await io.writeJSON(doc);
    return { text: JSON.stringify(json), resources: resources as Record<string, Uint8Array> };
  }

  it('reads its buffer and image when given, and says what it dropped when the image is missing', async () => {
    const { text, resources } = await gltfWithFiles();
    const full = await readGarmentDocument('coat.gltf', text, { resources });
    expect(full.notes).toEqual([]);
    expect((await readGlbParts(await writeGarmentGlb(full, full.mesh.positions))).images).toEqual([CHECK_PNG]);
    const noImage = await readGarmentDocument('coat.gltf', text, { resources: { 'coat.bin': resources['coat.bin'] } });
    expect(noImage.notes).toEqual([expect.stringMatching(/coat\.gltf: texture 'check\.png' \(file not given\) dropped/)]);
    const out = await writeGarmentGlb(noImage, noImage.mesh.positions);
    expect(await errorsOf(out)).toEqual([]);
    expect((await readGlbParts(out)).images).toEqual([]);
    const corrupt = await readGarmentDocument('coat.gltf', text, { resources: { ...resources, 'check.png': new Uint8Array([1, 2, 3, 4, 5, 6, 7, 8, 9, 10]) } });
    expect(corrupt.notes.join()).toMatch(/dropped \(image missing or not a PNG/);
  });

  it('refuses a missing buffer with a clear error', async () => {
    const { text } = await gltfWithFiles();
    await expect(readGarmentDocument('coat.gltf', text)).rejects.toThrow(/coat\.gltf refers to the external file 'coat\.bin', which was not given/);
  });

  it('refuses what is not a garment file', async () => {
    await expect(readGarmentDocument('a.gltf', '{"asset": ')).rejects.toThrow(/neither a GLB file nor valid glTF JSON/);
    await expect(readGarmentDocument('a.gltf', '{"asset":{"version":"2.0"}}')).rejects.toThrow(/a\.gltf has no triangle mesh/);
    await expect(readGarmentDocument('a.ply', 'ply')).rejects.toThrow(/unsupported garment format '\.ply'/);
    const empty = new Document();
    empty.createScene().addChild(empty.createNode('n'));
    await expect(readGarmentDocument('b.glb', await new NodeIO().writeBinary(empty))).rejects.toThrow(/no triangle mesh/);
  });
});

describe('an OBJ garment with an MTL and a texture', () => {
  const obj = [
    'mtllib coat.mtl',
    'v 0 0 0', 'v 1 0 0', 'v 1 1 0', 'v 0 1 0', 'v 2 0 0', 'v 2 1 0',
    'vt 0 0', 'vt 1 0', 'vt 1 1', 'vt 0 1', 'vt 0.5 0.5',
    'vn 0 0 1',
    'g front', 'usemtl fabric', 'f 1/1/1 2/2/1 3/3/1 4/4/1',
    'usemtl trim', 'f 2/5/1 5/2/1 6/3/1 3/4/1', '',
  ].join('\n');
  const mtl = 'newmtl fabric\nKd 0.8 0.2 0.1\nNs 10\nmap_Kd -s 1 1 1 tex/check.png\nnewmtl trim\nKd 0.1 0.1 0.1\nd 0.5\n';

  it('becomes a GLB with one primitive per material, its colour and its texture', async () => {
    const g = await readGarmentDocument('coat.obj', obj, { resources: { 'coat.mtl': new TextEncoder().encode(mtl), 'tex/check.png': CHECK_PNG } });
    expect(g.notes).toEqual([]);
    expect(g.mesh.positions.length).toBe(18); // the OBJ's own vertices, in its order
    const out = await writeGarmentGlb(g, g.mesh.positions);
    expect(await errorsOf(out)).toEqual([]);
    const b = await readGlbParts(out);
    expect(b.primitives.length).toBe(2);
    expect(b.materials!.map((m: { name?: string }) => m.name)).toEqual(['fabric', 'trim']);
    expect(b.materials![0].pbrMetallicRoughness!.baseColorFactor!.slice(0, 3)).toEqual([0.8, 0.2, 0.1]);
    expect(b.materials![1].alphaMode).toBe('BLEND');
    expect(b.images).toEqual([CHECK_PNG]);
    // The corners' UVs: OBJ's v up, glTF's down. Vertex 2 of the OBJ is split (vt 2 and vt 5).
    const uv = Array.from(b.primitives[0].getAttribute('TEXCOORD_0')!.getArray()!);
    expect(uv.slice(0, 8)).toEqual([0, 1, 1, 1, 1, 0, 0, 0]);
    expect(Array.from(b.primitives[1].getAttribute('TEXCOORD_0')!.getArray()!).slice(0, 2)).toEqual([0.5, 0.5]);
  });

  it('without its MTL or texture still fits, and says what was left out', async () => {
    const g = await readGarmentDocument('coat.obj', obj);
    expect(g.notes).toEqual(['coat.obj: material library coat.mtl not given; materials left plain']);
    expect(await errorsOf(await writeGarmentGlb(g, g.mesh.positions))).toEqual([]);
    const h = await readGarmentDocument('coat.obj', obj, { resources: { 'coat.mtl': new TextEncoder().encode(mtl) } });
    expect(h.notes).toEqual(['coat.obj: texture tex/check.png not given; left out']);
  });

  it('written back as OBJ keeps its vt lines, groups and usemtl blocks, with normals recomputed', () => {
    const m = parseObj(obj, 'coat.obj');
    const p = moved(m.positions);
    const normals = new Float32Array(p.length);
    for (let i = 0; i < normals.length; i += 3) normals[i + 2] = 1;
    const out = replaceObjPositions(obj, 'coat.obj', p, { normals });
    const lines = out.split('\n');
    const keep = (l: string) => /^(vt|g|usemtl|mtllib) /.test(l);
    expect(lines.filter(keep)).toEqual(obj.split('\n').filter(keep));
    expect(lines.filter((l) => l.startsWith('vn '))).toHaveLength(6);
    expect(lines.filter((l) => l.startsWith('f '))).toEqual(['f 1/1/1 2/2/2 3/3/3 4/4/4', 'f 2/5/2 5/2/5 6/3/6 3/4/3']);
    expect(Array.from(parseObj(out, 'back.obj').positions)).toEqual(Array.from(p));
    expectInputError(() => parseObj('v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/2 2/1 3/1\n', 'bad.obj', { look: true }), /bad\.obj, line 4/, /texture coordinate 2 is out of range/);
  });
});

describe('a body split at UV seams', () => {
  it('is read welded: one vertex per place, so the surface has no cracks', async () => {
    const tube = cylinderGarment(() => 0.16);
    const t = await texturedTube(tube, RINGS, SEGMENTS);
    const r = readGltf(t.glb, 'body.glb');
    expect(r.mesh.positions.length / 3).toBe(RINGS * SEGMENTS);
    expect(r.notes.join()).toMatch(/body\.glb: 72 vertices split at seams \(UVs, normals\) welded, 1240 left/);
    // Closed again: every edge inside the tube has two faces (only the two rims are open).
    expect(checkMesh(r.mesh, 'body').boundaryEdges).toBe(2 * SEGMENTS);
  });
});
