// A shop product as a test fixture: the tube garment of the WASM tests (cylinderGarment) as a
// textured GLB of two primitives (upper and lower half, each with its own material), split at a
// UV seam down the back as real product files are, under a translated node, with a PNG
// base-colour texture, KHR_texture_transform, KHR_materials_sheen and a COLOR_0 attribute.
import { deflateSync } from 'node:zlib';
import { Document, NodeIO } from '@gltf-transform/core';
import { KHRONOS_EXTENSIONS, KHRMaterialsSheen, KHRTextureTransform } from '@gltf-transform/extensions';
import type { MeshData } from '../../web/src/io/types';

const CRC_TABLE = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});

function crc32(b: Uint8Array): number {
  let c = 0xffffffff;
  for (const x of b) c = CRC_TABLE[(c ^ x) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

/** A w x h RGB PNG whose pixel (x, y) is rgb(x, y). */
export function png(w: number, h: number, rgb: (x: number, y: number) => [number, number, number]): Uint8Array {
  const raw = new Uint8Array(h * (3 * w + 1));
  for (let y = 0; y < h; y++) for (let x = 0; x < w; x++) raw.set(rgb(x, y), y * (3 * w + 1) + 1 + 3 * x);
  const chunk = (type: string, data: Uint8Array) => {
    const out = new Uint8Array(12 + data.length);
    const dv = new DataView(out.buffer);
    dv.setUint32(0, data.length);
    out.set(new TextEncoder().encode(type), 4);
    out.set(data, 8);
    dv.setUint32(8 + data.length, crc32(out.subarray(4, 8 + data.length)));
    return out;
  };
  const ihdr = new Uint8Array(13);
  const dv = new DataView(ihdr.buffer);
  dv.setUint32(0, w); dv.setUint32(4, h); ihdr[8] = 8; ihdr[9] = 2;
  const parts = [new Uint8Array([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk('IHDR', ihdr), chunk('IDAT', deflateSync(raw)), chunk('IEND', new Uint8Array(0))];
  const out = new Uint8Array(parts.reduce((s, p) => s + p.length, 0));
  let o = 0;
  for (const p of parts) { out.set(p, o); o += p.length; }
  return out;
}

export const CHECK_PNG = png(16, 16, (x, y) => ((x >> 2) + (y >> 2)) % 2 ? [200, 40, 40] : [240, 230, 200]);
const NODE_OFFSET = [0, 0.125, 0]; // exact in float32

export interface TexturedTube {
  glb: Uint8Array;
  /** For each vertex of the fit mesh the GLB gives (primitives in order), its tube vertex. */
  tubeVertex: Uint32Array;
  primitives: number;
}

/**
 * The tube (ring-major, `segments` vertices per ring, no seam) as a textured two-primitive GLB.
 * Each primitive has the rings of its half (the middle ring in both) and a duplicate of the
 * first column at u = 1.
 */
export async function texturedTube(tube: MeshData, rings: number, segments: number): Promise<TexturedTube> {
  const doc = new Document();
  const buffer = doc.createBuffer();
  const sheen = doc.createExtension(KHRMaterialsSheen);
  const transform = doc.createExtension(KHRTextureTransform);
  const texture = doc.createTexture('check').setImage(CHECK_PNG).setMimeType('image/png');
  const mesh = doc.createMesh('tube');
  const tubeVertex: number[] = [];
  const half = Math.floor(rings / 2);
  for (const [r0, r1, colour] of [[0, half, [1, 0.2, 0.2, 1]], [half, rings - 1, [0.2, 0.2, 1, 1]]] as const) {
    const pos: number[] = [], uv: number[] = [], col: number[] = [], idx: number[] = [];
    const local = (i: number, k: number) => (i - r0) * (segments + 1) + k;
    for (let i = r0; i <= r1; i++) {
      for (let k = 0; k <= segments; k++) {
        const v = i * segments + (k % segments);
        tubeVertex.push(v);
        pos.push(tube.positions[3 * v] - NODE_OFFSET[0], tube.positions[3 * v + 1] - NODE_OFFSET[1], tube.positions[3 * v + 2] - NODE_OFFSET[2]);
        uv.push(k / segments, (i - r0) / (r1 - r0));
        col.push(...colour);
      }
    }
    // The tube's own triangles of these rings, with its winding, the seam column taken as k = S.
    for (let t = 0; t < tube.indices.length; t += 3) {
      const tri = [tube.indices[t], tube.indices[t + 1], tube.indices[t + 2]];
      const ring = tri.map((v) => Math.floor(v / segments));
      if (Math.min(...ring) < r0 || Math.max(...ring) > r1) continue;
      const ks = tri.map((v) => v % segments);
      const wraps = Math.max(...ks) === segments - 1 && Math.min(...ks) === 0;
      for (let c = 0; c < 3; c++) idx.push(local(ring[c], wraps && ks[c] === 0 ? segments : ks[c]));
    }
    const material = doc.createMaterial(r0 === 0 ? 'upper' : 'lower').setBaseColorFactor([1, 1, 1, 1]).setBaseColorTexture(texture)
      .setRoughnessFactor(0.9).setMetallicFactor(0).setDoubleSided(true)
      .setExtension('KHR_materials_sheen', sheen.createSheen().setSheenColorFactor([0.3, 0.3, 0.5]).setSheenRoughnessFactor(0.6));
    material.getBaseColorTextureInfo()!.setExtension('KHR_texture_transform', transform.createTransform().setScale([4, 2]));
    mesh.addPrimitive(doc.createPrimitive().setMaterial(material)
      .setAttribute('POSITION', doc.createAccessor().setType('VEC3').setArray(Float32Array.from(pos)).setBuffer(buffer))
      .setAttribute('TEXCOORD_0', doc.createAccessor().setType('VEC2').setArray(Float32Array.from(uv)).setBuffer(buffer))
      .setAttribute('COLOR_0', doc.createAccessor().setType('VEC4').setArray(Float32Array.from(col)).setBuffer(buffer))
      .setIndices(doc.createAccessor().setType('SCALAR').setArray(Uint16Array.from(idx)).setBuffer(buffer)));
  }
  doc.createScene().addChild(doc.createNode('product').setTranslation(NODE_OFFSET as [number, number, number]).setMesh(mesh));
  const glb = await new NodeIO().registerExtensions(KHRONOS_EXTENSIONS).writeBinary(doc);
  return { glb, tubeVertex: Uint32Array.from(tubeVertex), primitives: 2 };
}

/** A .gltf's JSON and every attribute, material and image of a GLB, to compare two files. */
export async function readGlbParts(glb: Uint8Array) {
  const doc = await new NodeIO().registerExtensions(KHRONOS_EXTENSIONS).readBinary(glb);
  const root = doc.getRoot();
  const json = await new NodeIO().registerExtensions(KHRONOS_EXTENSIONS).writeJSON(doc);
  return {
    doc,
    primitives: root.listMeshes().flatMap((m) => m.listPrimitives()),
    materials: json.json.materials,
    textures: json.json.textures,
    samplers: json.json.samplers,
    extensionsUsed: json.json.extensionsUsed ?? [],
    images: root.listTextures().map((t) => t.getImage()),
  };
}
