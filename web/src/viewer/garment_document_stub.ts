// TEMPORARY stand-in for web/src/io/garment_document.ts (the lead's, on main), with its names and
// shapes, until that lands: GLB garments only (plus a plain OBJ as one untextured primitive).
// Replaced by the real module on merge; nothing else may depend on its internals.
import { Document, WebIO, type Node as GltfNode, type Primitive } from '@gltf-transform/core';
import { parseObj } from '../io/obj';
import type { FileInput, MeshData } from '../io/types';

export interface GarmentPrimitiveMap {
  mesh: number;
  primitive: number;
  fitVertex: Uint32Array;
  world: number[];
}

export interface GarmentDocument {
  mesh: MeshData;
  format: 'gltf' | 'obj';
  notes: string[];
  /** private */
  _doc: Document;
  _maps: GarmentPrimitiveMap[];
  _prims: Primitive[];
}

const bytesOf = (input: FileInput) => (typeof input === 'string' ? new TextEncoder().encode(input) : input instanceof Uint8Array ? input : new Uint8Array(input));

export async function readGarmentDocument(name: string, input: FileInput, _options?: { resources?: Record<string, Uint8Array> }): Promise<GarmentDocument> {
  const bytes = bytesOf(input);
  const isGlb = bytes[0] === 0x67 && bytes[1] === 0x6c && bytes[2] === 0x54 && bytes[3] === 0x46;
  let doc: Document;
  let format: 'gltf' | 'obj' = 'gltf';
  if (isGlb) doc = await new WebIO().readBinary(bytes);
  else {
    const m = parseObj(bytes, name);
    format = 'obj';
    doc = new Document();
    const buffer = doc.createBuffer();
    const prim = doc.createPrimitive()
      .setAttribute('POSITION', doc.createAccessor().setType('VEC3').setArray(Float32Array.from(m.positions)).setBuffer(buffer))
      .setIndices(doc.createAccessor().setType('SCALAR').setArray(Uint32Array.from(m.indices)).setBuffer(buffer));
    doc.createScene().addChild(doc.createNode(name).setMesh(doc.createMesh(name).addPrimitive(prim)));
  }
  const meshes = doc.getRoot().listMeshes();
  const positions: number[] = [];
  const indices: number[] = [];
  const weld = new Map<string, number>();
  const maps: GarmentPrimitiveMap[] = [];
  const prims: Primitive[] = [];
  const visit = (node: GltfNode) => {
    const mesh = node.getMesh();
    if (mesh) {
      const world = Array.from(node.getWorldMatrix());
      mesh.listPrimitives().forEach((prim, p) => {
        const a = prim.getAttribute('POSITION')!.getArray()!;
        const n = a.length / 3;
        const fitVertex = new Uint32Array(n);
        for (let i = 0; i < n; i++) {
          const x = a[3 * i], y = a[3 * i + 1], z = a[3 * i + 2];
          const w = [0, 1, 2].map((r) => world[r] * x + world[4 + r] * y + world[8 + r] * z + world[12 + r]);
          const key = w.map((v) => v.toFixed(6)).join(',');
          let f = weld.get(key);
          if (f === undefined) {
            f = positions.length / 3;
            positions.push(...w);
            weld.set(key, f);
          }
          fitVertex[i] = f;
        }
        const idx = prim.getIndices()?.getArray() ?? Uint32Array.from({ length: n }, (_, i) => i);
        for (const i of idx) indices.push(fitVertex[i]);
        maps.push({ mesh: meshes.indexOf(mesh), primitive: p, fitVertex, world });
        prims.push(prim);
      });
    }
    for (const c of node.listChildren()) visit(c);
  };
  for (const scene of doc.getRoot().listScenes()) for (const n of scene.listChildren()) visit(n);
  return { mesh: { positions: Float64Array.from(positions), indices: Uint32Array.from(indices) }, format, notes: [], _doc: doc, _maps: maps, _prims: prims };
}

export async function writeGarmentGlb(g: GarmentDocument, positions: Float64Array, _options?: { name?: string }): Promise<Uint8Array> {
  g._maps.forEach((m, i) => {
    const w = m.world;
    // The stub's worlds are rigid or translations: the inverse of the affine part by hand.
    const inv = invert(w);
    const out = new Float32Array(3 * m.fitVertex.length);
    m.fitVertex.forEach((f, v) => {
      const x = positions[3 * f], y = positions[3 * f + 1], z = positions[3 * f + 2];
      for (let r = 0; r < 3; r++) out[3 * v + r] = inv[r] * x + inv[4 + r] * y + inv[8 + r] * z + inv[12 + r];
    });
    g._prims[i].getAttribute('POSITION')!.setArray(out);
  });
  return new WebIO().writeBinary(g._doc);
}

export function garmentGlbMaps(g: GarmentDocument): GarmentPrimitiveMap[] {
  return g._maps;
}

function invert(m: number[]): number[] {
  const [a, b, c, , d, e, f, , g, h, i] = m;
  const det = a * (e * i - f * h) - d * (b * i - c * h) + g * (b * f - c * e);
  const r = [
    (e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det,
    (f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det,
    (d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det,
  ];
  const t = [m[12], m[13], m[14]];
  const out = [r[0], r[1], r[2], 0, r[3], r[4], r[5], 0, r[6], r[7], r[8], 0, 0, 0, 0, 1];
  for (let k = 0; k < 3; k++) out[12 + k] = -(out[k] * t[0] + out[4 + k] * t[1] + out[8 + k] * t[2]);
  return out;
}
