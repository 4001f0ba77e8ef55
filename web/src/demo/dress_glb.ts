// The demo dress as a product file: a GLB (built with @gltf-transform/core) with one primitive
// (POSITION, NORMAL, TEXCOORD_0) and a PBR material whose base colour is the woven check of
// fabric.ts, so that the demo goes through the same garment reader as a shop's product file.
//
// UV layout, as a pattern cut from one length of check would have it: u runs around the body,
// v down from the top edge, both in repeats of the check (FABRIC_REPEAT_M each way; the sampler
// repeats the texture). The number of repeats around is a whole number at the hip, so the check
// matches across the one seam, at the back (angle pi), where u wraps from its end to 0: the
// vertices of that column are split there (two UVs each), as real product meshes are.
import { Document, WebIO, type Texture } from '@gltf-transform/core';
import type { DemoDress } from './dress';
import { FABRIC_FILE, FABRIC_REPEAT_M } from './fabric';

export interface DemoDressGlbOptions {
  /** Node, mesh and material names (default 'demo dress'). */
  name?: string;
}

/** The dress (makeDemoDress) as GLB bytes, textured with `fabricPng` (public/demo/fabric_check.png). */
export async function demoDressGlb(dress: DemoDress, fabricPng: Uint8Array, options: DemoDressGlbOptions = {}): Promise<Uint8Array> {
  const { positions, info } = dress;
  const { rings, segments } = info;
  const name = options.name ?? 'demo dress';
  const columns = segments + 1; // the seam column twice: u = 0 and u = its end
  const count = rings * columns;
  // Column c of the layout is angle index j: c = 0 at the back, going round to the back again.
  const angleOf = (c: number) => (c + segments / 2) % segments;

  const around = Math.max(1, Math.round(ringGirth(positions, hipRing(positions, info), segments) / FABRIC_REPEAT_M));
  const down = columnLengths(positions, rings, segments);
  const normals = gridNormals(positions, rings, segments);

  const pos = new Float32Array(3 * count), nrm = new Float32Array(3 * count), uv = new Float32Array(2 * count);
  for (let k = 0; k < rings; k++) {
    for (let c = 0; c < columns; c++) {
      const src = k * segments + angleOf(c), dst = k * columns + c;
      for (let a = 0; a < 3; a++) {
        pos[3 * dst + a] = positions[3 * src + a];
        nrm[3 * dst + a] = normals[3 * src + a];
      }
      uv[2 * dst] = (around * c) / segments;
      uv[2 * dst + 1] = down[k] / FABRIC_REPEAT_M;
    }
  }
  // The dress's triangles (counter-clockwise from outside), on the split columns.
  const tris = new Uint32Array(6 * (rings - 1) * segments);
  let t = 0;
  for (let k = 0; k + 1 < rings; k++) {
    for (let c = 0; c < segments; c++) {
      const a = k * columns + c, b = a + 1, cc = a + columns, d = b + columns;
      // Angle grows with c as with j in makeDemoDress, so the same winding.
      tris.set([a, cc, d, a, d, b], t);
      t += 6;
    }
  }

  const doc = new Document();
  const buffer = doc.createBuffer();
  const texture: Texture = doc.createTexture(FABRIC_FILE).setImage(fabricPng).setMimeType('image/png').setURI(FABRIC_FILE);
  const material = doc.createMaterial('woven check')
    .setBaseColorTexture(texture)
    .setMetallicFactor(0)
    .setRoughnessFactor(0.9)
    .setDoubleSided(true); // the inside of the dress shows at its top edge and hem
  material.getBaseColorTextureInfo()!
    .setWrapS(10497).setWrapT(10497) // REPEAT
    .setMinFilter(9987).setMagFilter(9729); // LINEAR_MIPMAP_LINEAR, LINEAR
  const primitive = doc.createPrimitive()
    .setAttribute('POSITION', doc.createAccessor().setType('VEC3').setArray(pos).setBuffer(buffer))
    .setAttribute('NORMAL', doc.createAccessor().setType('VEC3').setArray(nrm).setBuffer(buffer))
    .setAttribute('TEXCOORD_0', doc.createAccessor().setType('VEC2').setArray(uv).setBuffer(buffer))
    .setIndices(doc.createAccessor().setType('SCALAR').setArray(tris).setBuffer(buffer))
    .setMaterial(material);
  const mesh = doc.createMesh(name).addPrimitive(primitive);
  const node = doc.createNode(name).setMesh(mesh);
  doc.createScene('dress').addChild(node);
  doc.getRoot().setDefaultScene(doc.getRoot().listScenes()[0]);
  doc.getRoot().getAsset().generator = 'garment-fit demo dress (web/src/demo/dress_glb.ts)';
  return new WebIO().writeBinary(doc);
}

// The ring at the dress's hip height (where the skirt starts to flare).
function hipRing(positions: Float64Array, info: DemoDress['info']): number {
  let best = 0;
  for (let k = 0; k < info.rings; k++) {
    if (Math.abs(positions[3 * k * info.segments + 1] - info.hipY) < Math.abs(positions[3 * best * info.segments + 1] - info.hipY)) best = k;
  }
  return best;
}

function ringGirth(p: Float64Array, k: number, segments: number): number {
  let girth = 0;
  for (let j = 0; j < segments; j++) {
    const a = 3 * (k * segments + j), b = 3 * (k * segments + ((j + 1) % segments));
    girth += Math.hypot(p[b] - p[a], p[b + 1] - p[a + 1], p[b + 2] - p[a + 2]);
  }
  return girth;
}

// Distance from the top edge down to each ring, along the cloth (averaged over the columns).
function columnLengths(p: Float64Array, rings: number, segments: number): Float64Array {
  const out = new Float64Array(rings);
  for (let k = 1; k < rings; k++) {
    let sum = 0;
    for (let j = 0; j < segments; j++) {
      const a = 3 * ((k - 1) * segments + j), b = 3 * (k * segments + j);
      sum += Math.hypot(p[b] - p[a], p[b + 1] - p[a + 1], p[b + 2] - p[a + 2]);
    }
    out[k] = out[k - 1] + sum / segments;
  }
  return out;
}

// Area-weighted vertex normals of the closed ring grid (no seam: the split vertices share them).
function gridNormals(p: Float64Array, rings: number, segments: number): Float32Array {
  const n = new Float64Array(p.length);
  const add = (i: number, j: number, k: number) => {
    const ax = p[3 * j] - p[3 * i], ay = p[3 * j + 1] - p[3 * i + 1], az = p[3 * j + 2] - p[3 * i + 2];
    const bx = p[3 * k] - p[3 * i], by = p[3 * k + 1] - p[3 * i + 1], bz = p[3 * k + 2] - p[3 * i + 2];
    const cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
    for (const v of [i, j, k]) {
      n[3 * v] += cx;
      n[3 * v + 1] += cy;
      n[3 * v + 2] += cz;
    }
  };
  for (let k = 0; k + 1 < rings; k++) {
    for (let j = 0; j < segments; j++) {
      const a = k * segments + j, b = k * segments + ((j + 1) % segments), c = a + segments, d = b + segments;
      add(a, c, d);
      add(a, d, b);
    }
  }
  const out = new Float32Array(p.length);
  for (let v = 0; v < p.length; v += 3) {
    const l = Math.hypot(n[v], n[v + 1], n[v + 2]) || 1;
    out[v] = n[v] / l;
    out[v + 1] = n[v + 1] / l;
    out[v + 2] = n[v + 2] / l;
  }
  return out;
}
