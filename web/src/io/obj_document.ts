// An OBJ garment as a glTF document: one primitive per material (`usemtl`), a glTF vertex per
// distinct (v, vt) pair of the faces, the MTL's diffuse colour, opacity and `map_Kd` texture as a
// PBR material. So an OBJ product written as GLB keeps its look, and the viewer shows it.
import { Document, type Material } from '@gltf-transform/core';
import type { GarmentPrimitiveMap, MeshData } from './types';
import type { ObjLook } from './obj';
import { vertexNormals } from './normals';

const IDENTITY = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];

/** One `newmtl` of an MTL file, the parts glTF's metallic-roughness model has. */
export interface MtlMaterial {
  name: string;
  /** Kd, linear-ish RGB as the file gives it. */
  diffuse?: [number, number, number];
  /** d (or 1 - Tr). */
  opacity?: number;
  /** Ns, the Phong exponent. */
  shininess?: number;
  /** map_Kd file name, as written. */
  diffuseMap?: string;
}

/** Parses an MTL file's materials (unknown statements are ignored). */
export function parseMtl(text: string): MtlMaterial[] {
  const out: MtlMaterial[] = [];
  let cur: MtlMaterial | undefined;
  for (const raw of text.split(/\r?\n/)) {
    const line = raw.replace(/#.*/, '').trim();
    if (!line) continue;
    const [key, ...rest] = line.split(/\s+/);
    const nums = rest.map(Number);
    if (key === 'newmtl') { cur = { name: rest.join(' ') }; out.push(cur); continue; }
    if (!cur) continue;
    if (key === 'Kd' && nums.length >= 3 && nums.slice(0, 3).every(Number.isFinite)) cur.diffuse = [nums[0], nums[1], nums[2]];
    else if (key === 'd' && Number.isFinite(nums[0])) cur.opacity = nums[0];
    else if (key === 'Tr' && Number.isFinite(nums[0]) && cur.opacity === undefined) cur.opacity = 1 - nums[0];
    else if (key === 'Ns' && Number.isFinite(nums[0])) cur.shininess = nums[0];
    // The file name is the last token: options such as "-s 1 1 1" come before it.
    else if (key === 'map_Kd' && rest.length) cur.diffuseMap = rest[rest.length - 1];
  }
  return out;
}

function fileOf(resources: Record<string, Uint8Array>, ref: string): Uint8Array | undefined {
  const plain = ref.replace(/\\/g, '/');
  const base = plain.split('/').pop()!;
  return resources[ref] ?? resources[plain] ?? resources[base];
}

function mimeOf(file: string): string | undefined {
  const ext = file.split('.').pop()!.toLowerCase();
  return ext === 'png' ? 'image/png' : ext === 'jpg' || ext === 'jpeg' ? 'image/jpeg' : ext === 'webp' ? 'image/webp' : undefined;
}

/**
 * The glTF document of an OBJ garment read with its look, and how its primitives map to the OBJ's
 * vertices. `resources` holds the `.mtl` files and textures by the names the files use; what is
 * missing is left out with a note.
 */
export function objDocument(obj: MeshData & { look?: ObjLook }, name: string, resources: Record<string, Uint8Array>): { document: Document; maps: GarmentPrimitiveMap[]; notes: string[] } {
  const look = obj.look!;
  const notes: string[] = [];
  const doc = new Document();
  const buffer = doc.createBuffer();
  const mtl = new Map<string, MtlMaterial>();
  for (const lib of look.mtllibs) {
    const file = fileOf(resources, lib);
    if (!file) { notes.push(`${name}: material library ${lib} not given; materials left plain`); continue; }
    for (const m of parseMtl(new TextDecoder().decode(file))) mtl.set(m.name, m);
  }
  const textures = new Map<string, ReturnType<Document['createTexture']> | null>();
  const missing: string[] = [];
  const material = (m: MtlMaterial): Material => {
    const mat = doc.createMaterial(m.name).setMetallicFactor(0).setDoubleSided(true);
    const [r, g, b] = m.diffuse ?? [0.8, 0.8, 0.8];
    const alpha = Math.min(Math.max(m.opacity ?? 1, 0), 1);
    mat.setBaseColorFactor([r, g, b, alpha]);
    if (alpha < 1) mat.setAlphaMode('BLEND');
    // Phong exponent to roughness (Blinn-Phong to GGX: alpha = sqrt(2 / (Ns + 2))).
    mat.setRoughnessFactor(m.shininess !== undefined ? Math.min(1, Math.sqrt(Math.sqrt(2 / (Math.max(m.shininess, 0) + 2)))) : 0.8);
    if (m.diffuseMap) {
      let tex = textures.get(m.diffuseMap);
      if (tex === undefined) {
        const file = fileOf(resources, m.diffuseMap);
        const mime = mimeOf(m.diffuseMap);
        tex = file && mime ? doc.createTexture(m.diffuseMap).setImage(file).setMimeType(mime).setURI(m.diffuseMap.replace(/\\/g, '/').split('/').pop()!) : null;
        if (!tex) missing.push(m.diffuseMap);
        textures.set(m.diffuseMap, tex);
      }
      if (tex) mat.setBaseColorTexture(tex);
    }
    return mat;
  };

  const normals = vertexNormals(obj);
  const scene = doc.createScene();
  const gmesh = doc.createMesh(name.replace(/^.*[\\/ ]/, '').replace(/\.obj$/i, '') || 'garment');
  scene.addChild(doc.createNode(gmesh.getName()).setMesh(gmesh));
  const maps: GarmentPrimitiveMap[] = [];
  const ntri = obj.indices.length / 3;
  const groups = look.materials.length ? look.materials.length + 1 : 1;
  const hasUv = look.uvs.length > 0;
  for (let gi = -1; gi < groups - 1; gi++) {
    // Triangles of this material, and the distinct (v, vt) pairs they use.
    const key = new Map<number, number>();
    let fitVertex: number[] = [], uvOf: number[] = [];
    const tris: number[] = [];
    for (let t = 0; t < ntri; t++) {
      if ((look.materials.length ? look.triangleMaterial[t] : -1) !== gi) continue;
      for (let k = 0; k < 3; k++) {
        const v = obj.indices[3 * t + k], uv = look.cornerUv[3 * t + k];
        const id = v * (look.uvs.length / 2 + 1) + (uv + 1);
        let out = key.get(id);
        if (out === undefined) { out = fitVertex.length; key.set(id, out); fitVertex.push(v); uvOf.push(uv); }
        tris.push(out);
      }
    }
    if (!tris.length) continue;
    // In the OBJ's vertex order (an OBJ without UVs or materials maps one to one).
    const order = fitVertex.map((_, i) => i).sort((a, b) => fitVertex[a] - fitVertex[b] || uvOf[a] - uvOf[b]);
    const rank = new Int32Array(order.length);
    order.forEach((o, r) => { rank[o] = r; });
    for (let i = 0; i < tris.length; i++) tris[i] = rank[tris[i]];
    fitVertex = order.map((o) => fitVertex[o]);
    uvOf = order.map((o) => uvOf[o]);
    const n = fitVertex.length;
    const pos = new Float32Array(3 * n), nor = new Float32Array(3 * n);
    for (let i = 0; i < n; i++) {
      for (let k = 0; k < 3; k++) { pos[3 * i + k] = obj.positions[3 * fitVertex[i] + k]; nor[3 * i + k] = normals[3 * fitVertex[i] + k]; }
    }
    const prim = doc.createPrimitive()
      .setAttribute('POSITION', doc.createAccessor().setType('VEC3').setArray(pos).setBuffer(buffer))
      .setAttribute('NORMAL', doc.createAccessor().setType('VEC3').setArray(nor).setBuffer(buffer))
      .setIndices(doc.createAccessor().setType('SCALAR').setArray(n < 65536 ? Uint16Array.from(tris) : Uint32Array.from(tris)).setBuffer(buffer));
    if (hasUv) {
      // OBJ's v runs up from the image's bottom, glTF's down from its top.
      const uv = new Float32Array(2 * n);
      for (let i = 0; i < n; i++) if (uvOf[i] >= 0) { uv[2 * i] = look.uvs[2 * uvOf[i]]; uv[2 * i + 1] = 1 - look.uvs[2 * uvOf[i] + 1]; }
      prim.setAttribute('TEXCOORD_0', doc.createAccessor().setType('VEC2').setArray(uv).setBuffer(buffer));
    }
    if (gi >= 0) {
      const m = mtl.get(look.materials[gi]);
      prim.setMaterial(material(m ?? { name: look.materials[gi] }));
    }
    maps.push({ mesh: 0, primitive: gmesh.listPrimitives().length, fitVertex: Uint32Array.from(fitVertex), world: IDENTITY });
    gmesh.addPrimitive(prim);
  }
  if (missing.length) notes.push(`${name}: texture${missing.length > 1 ? 's' : ''} ${missing.join(', ')} not given; left out`);
  const unknownMaterials = look.mtllibs.length ? look.materials.filter((m) => !mtl.has(m)) : [];
  if (unknownMaterials.length && mtl.size) notes.push(`${name}: material${unknownMaterials.length > 1 ? 's' : ''} ${unknownMaterials.join(', ')} not in the MTL; left plain`);
  return { document: doc, maps, notes };
}
