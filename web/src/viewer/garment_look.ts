// The fitted garment as the product file has it: its own primitives, materials and textures.
// The GLB that the export writes (writeGarmentGlb) is loaded once with three's GLTFLoader; each
// fit result then moves its primitives in place (positions through the primitive's map to the
// fit mesh, the node's world matrix undone; normals from the fit mesh, the same for vertices
// that coincide, so that UV seams stay smooth), without parsing a GLB per edit. Shared by the app's viewer and <garment-fit-view>.
import { BufferAttribute, DoubleSide, DynamicDrawUsage, Group, Mesh, MeshStandardMaterial, Vector3, type BufferGeometry, type ColorRepresentation, type Material } from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import type { GarmentPrimitiveMap } from '../io/garment_document';

export type { GarmentPrimitiveMap };

interface Part {
  mesh: Mesh<BufferGeometry, MeshStandardMaterial>;
  map: GarmentPrimitiveMap;
  /** Fit (world) space to the primitive's own: the inverse of map.world, column-major. */
  inverse: Float64Array;
  /** World normals to the primitive's space: the transpose of world's 3 x 3 part. */
  normalMatrix: Float64Array;
}

export interface GarmentLookOptions {
  /** The fit mesh the maps refer to (GarmentDocument.mesh): its triangles, and its vertices that coincide. */
  fitMesh: { positions: ArrayLike<number>; indices: ArrayLike<number> };
  /** The garment colour: for every primitive of an untextured garment, for primitives without a material of a textured one. */
  untexturedColor: ColorRepresentation;
  /** Called once per material (e.g. a polygon offset over the body). */
  configure?: (m: MeshStandardMaterial) => void;
  /**
   * Metres per unit of the file (1: in metres). Fit positions come in metres; the file's node
   * transforms are in its own units: the look is drawn scaled by this.
   */
  unitScale?: number;
}

export class GarmentLook {
  /** Add to the scene as it is (identity): the file's node transforms are inside it. */
  readonly root: Group;
  /** Whether some primitive draws a base-colour texture. */
  readonly textured: boolean;
  /** Fit vertices the maps refer to (1 + the largest index). */
  readonly fitVertices: number;
  private readonly parts: Part[];
  private readonly untextured: MeshStandardMaterial[];
  private unitsPerMetre = 1;
  private readonly indices: ArrayLike<number>;
  /** Per fit vertex, the first fit vertex at its place (seams are split there, the fit keeps them shut). */
  private readonly weld: Uint32Array;
  private readonly normals: Float32Array;

  private constructor(root: Group, parts: Part[], untextured: MeshStandardMaterial[], textured: boolean, fitMesh: GarmentLookOptions['fitMesh']) {
    this.root = root;
    this.indices = fitMesh.indices;
    this.weld = coincident(fitMesh.positions);
    this.normals = new Float32Array(fitMesh.positions.length);
    this.parts = parts;
    this.untextured = untextured;
    this.textured = textured;
    let n = 0;
    for (const { map } of parts) for (const f of map.fitVertex) n = Math.max(n, f + 1);
    this.fitVertices = n;
  }

  /**
   * Loads `glb` (written by writeGarmentGlb) whose primitives `maps` (garmentGlbMaps) tie to the
   * fit mesh. Primitives without a map are left out; triangles only (lines and points are).
   */
  static async load(glb: Uint8Array, maps: GarmentPrimitiveMap[], options: GarmentLookOptions): Promise<GarmentLook> {
    const data = glb.byteOffset === 0 && glb.byteLength === glb.buffer.byteLength ? glb.buffer : glb.slice().buffer;
    const gltf = await new GLTFLoader().parseAsync(data as ArrayBuffer, '');
    const byKey = new Map(maps.map((m) => [`${m.mesh}/${m.primitive}`, m]));
    const parts: Part[] = [];
    const drop: Mesh[] = [];
    const geometries = new Set<BufferGeometry>();
    const materials = new Map<Material, MeshStandardMaterial>();
    const plain: MeshStandardMaterial[] = [];
    let textured = false;
    gltf.scene.updateMatrixWorld(true);
    gltf.scene.traverse((o) => {
      if (!(o as Mesh).isMesh) return;
      const mesh = o as Mesh;
      const a = gltf.parser.associations.get(mesh) as { meshes?: number; primitives?: number } | undefined;
      const map = a?.meshes !== undefined && a.primitives !== undefined ? byKey.get(`${a.meshes}/${a.primitives}`) : undefined;
      const position = mesh.geometry.getAttribute('position');
      if (!map || !position || position.count !== map.fitVertex.length || Array.isArray(mesh.material)) {
        drop.push(mesh);
        return;
      }
      // Its own geometry, with positions and normals of its own to update in place.
      if (geometries.has(mesh.geometry)) mesh.geometry = mesh.geometry.clone();
      geometries.add(mesh.geometry);
      const n = position.count;
      mesh.geometry.setAttribute('position', new BufferAttribute(new Float32Array(3 * n), 3).setUsage(DynamicDrawUsage));
      mesh.geometry.setAttribute('normal', new BufferAttribute(new Float32Array(3 * n), 3).setUsage(DynamicDrawUsage));
      let material = materials.get(mesh.material);
      if (!material) {
        // GLTFLoader's default material (a primitive without one) has no glTF index.
        const fromFile = (gltf.parser.associations.get(mesh.material) as { materials?: number } | undefined)?.materials !== undefined;
        material = garmentMaterial(mesh.material, fromFile);
        if (material.map) textured = true;
        if (!fromFile) plain.push(material);
        options.configure?.(material);
        materials.set(mesh.material, material);
      }
      mesh.material = material;
      parts.push({ mesh: mesh as Part['mesh'], map, inverse: invertAffine(map.world), normalMatrix: transpose3(map.world) });
    });
    for (const m of drop) m.removeFromParent();
    // An untextured garment is drawn in the garment colour, as any plain garment; a textured one
    // as its file has it, but for primitives that have no material at all.
    const untextured = textured ? plain : [...materials.values()];
    const root = new Group();
    root.name = 'garment look';
    root.add(gltf.scene);
    const look = new GarmentLook(root, parts, untextured, textured, options.fitMesh);
    look.setUntexturedColor(options.untexturedColor);
    look.setUnitScale(options.unitScale ?? 1);
    return look;
  }

  /** Metres per unit of the file: fit positions (metres) are put in its units, the look drawn scaled by it. */
  setUnitScale(metresPerUnit: number): void {
    this.root.scale.setScalar(metresPerUnit);
    this.unitsPerMetre = 1 / metresPerUnit;
  }

  /** Moves every primitive to fit positions (xyz per fit vertex of the fit mesh, metres). */
  setPositions(positions: ArrayLike<number>): void {
    if (positions.length !== this.normals.length) throw new Error(`GarmentLook: ${positions.length / 3} positions for a fit mesh of ${this.normals.length / 3} vertices`);
    const normals = seamlessNormals(positions, this.indices, this.weld, this.normals);
    const k = this.unitsPerMetre;
    for (const { mesh, map, inverse: m, normalMatrix: r } of this.parts) {
      const g = mesh.geometry;
      const pa = g.getAttribute('position') as BufferAttribute, na = g.getAttribute('normal') as BufferAttribute;
      const p = pa.array as Float32Array, nn = na.array as Float32Array;
      const fv = map.fitVertex;
      for (let i = 0; i < fv.length; i++) {
        const f = 3 * fv[i];
        const x = k * positions[f], y = k * positions[f + 1], z = k * positions[f + 2];
        p[3 * i] = m[0] * x + m[4] * y + m[8] * z + m[12];
        p[3 * i + 1] = m[1] * x + m[5] * y + m[9] * z + m[13];
        p[3 * i + 2] = m[2] * x + m[6] * y + m[10] * z + m[14];
        const u = normals[f], v = normals[f + 1], w = normals[f + 2];
        const nx = r[0] * u + r[1] * v + r[2] * w, ny = r[3] * u + r[4] * v + r[5] * w, nz = r[6] * u + r[7] * v + r[8] * w;
        const l = Math.hypot(nx, ny, nz) || 1;
        nn[3 * i] = nx / l;
        nn[3 * i + 1] = ny / l;
        nn[3 * i + 2] = nz / l;
      }
      pa.needsUpdate = true;
      na.needsUpdate = true;
      g.computeBoundingSphere();
      g.computeBoundingBox();
    }
  }

  /** Each primitive's vertices as drawn, in world space (metres): for tests. */
  worldPositions(): { mesh: number; primitive: number; positions: number[] }[] {
    this.root.updateMatrixWorld(true);
    const v = new Vector3();
    return this.parts.map(({ mesh, map }) => {
      const a = mesh.geometry.getAttribute('position');
      const positions: number[] = [];
      for (let i = 0; i < a.count; i++) positions.push(...v.fromBufferAttribute(a, i).applyMatrix4(mesh.matrixWorld).toArray());
      return { mesh: map.mesh, primitive: map.primitive, positions };
    });
  }

  /** The colour of an untextured garment (a textured one keeps its file's look; its primitives without a material take it). */
  setUntexturedColor(c: ColorRepresentation): void {
    for (const m of this.untextured) m.color.set(c);
  }

  setWireframe(on: boolean): void {
    for (const p of this.parts) p.mesh.material.wireframe = on;
  }

  dispose(): void {
    const done = new Set<object>();
    for (const { mesh } of this.parts) {
      mesh.geometry.dispose();
      const m = mesh.material;
      if (done.has(m)) continue;
      done.add(m);
      m.map?.dispose();
      m.normalMap?.dispose();
      m.roughnessMap?.dispose();
      m.metalnessMap?.dispose();
      m.aoMap?.dispose();
      m.emissiveMap?.dispose();
      m.dispose();
    }
  }
}

/**
 * The material a primitive is drawn with: its file's (double-sided, since a garment is a shell
 * whose inside shows at its openings), or, for a primitive without one (GLTFLoader's default is
 * fully metallic: black without an environment map), a plain cloth-like one.
 */
function garmentMaterial(m: Material, fromFile: boolean): MeshStandardMaterial {
  if (!fromFile || !(m as MeshStandardMaterial).isMeshStandardMaterial) {
    return new MeshStandardMaterial({ roughness: 0.85, metalness: 0, side: DoubleSide, vertexColors: (m as MeshStandardMaterial).vertexColors ?? false });
  }
  const s = m as MeshStandardMaterial;
  s.side = DoubleSide;
  return s;
}

/** Per vertex, the first vertex with exactly its position. */
function coincident(p: ArrayLike<number>): Uint32Array {
  const first = new Map<string, number>();
  const out = new Uint32Array(p.length / 3);
  for (let i = 0; i < out.length; i++) {
    const key = `${p[3 * i]},${p[3 * i + 1]},${p[3 * i + 2]}`;
    const f = first.get(key);
    if (f === undefined) first.set(key, (out[i] = i));
    else out[i] = f;
  }
  return out;
}

/**
 * Area-weighted unit vertex normals of a triangle mesh (xyz per vertex), summed over the
 * vertices `weld` puts together, written into `out`.
 */
function seamlessNormals(positions: ArrayLike<number>, indices: ArrayLike<number>, weld: Uint32Array, out: Float32Array): Float32Array {
  out.fill(0);
  for (let t = 0; t + 2 < indices.length; t += 3) {
    const ia = indices[t], ib = indices[t + 1], ic = indices[t + 2];
    const a = 3 * ia, b = 3 * ib, c = 3 * ic;
    const ux = positions[b] - positions[a], uy = positions[b + 1] - positions[a + 1], uz = positions[b + 2] - positions[a + 2];
    const vx = positions[c] - positions[a], vy = positions[c + 1] - positions[a + 1], vz = positions[c + 2] - positions[a + 2];
    const nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
    for (const v of [weld[ia], weld[ib], weld[ic]]) {
      out[3 * v] += nx;
      out[3 * v + 1] += ny;
      out[3 * v + 2] += nz;
    }
  }
  for (let i = 0; i < weld.length; i++) {
    const w = 3 * weld[i], v = 3 * i;
    const x = out[w], y = out[w + 1], z = out[w + 2];
    const l = Math.hypot(x, y, z);
    // Representatives come first (weld[i] <= i), so they are still unnormalized here.
    if (w === v) continue;
    out[v] = l > 0 ? x / l : 0;
    out[v + 1] = l > 0 ? y / l : 1;
    out[v + 2] = l > 0 ? z / l : 0;
  }
  for (let i = 0; i < weld.length; i++) {
    if (weld[i] !== i) continue;
    const v = 3 * i, l = Math.hypot(out[v], out[v + 1], out[v + 2]);
    if (l > 0) {
      out[v] /= l;
      out[v + 1] /= l;
      out[v + 2] /= l;
    } else out[v + 1] = 1;
  }
  return out;
}

/** The inverse of an affine column-major 4 x 4 matrix. */
function invertAffine(m: number[]): Float64Array {
  const [a, b, c, , d, e, f, , g, h, i] = m;
  const det = a * (e * i - f * h) - d * (b * i - c * h) + g * (b * f - c * e);
  const k = det === 0 ? 0 : 1 / det;
  const out = new Float64Array(16);
  out.set([(e * i - f * h) * k, (c * h - b * i) * k, (b * f - c * e) * k, 0,
    (f * g - d * i) * k, (a * i - c * g) * k, (c * d - a * f) * k, 0,
    (d * h - e * g) * k, (b * g - a * h) * k, (a * e - b * d) * k, 0]);
  for (let r = 0; r < 3; r++) out[12 + r] = -(out[r] * m[12] + out[4 + r] * m[13] + out[8 + r] * m[14]);
  out[15] = 1;
  return out;
}

// Row-major 3 x 3 of M^T for column-major M: r[3 * row + col] = M[col][row] = m[4 * row + col].
// n_local = M^T n_world (undoes the normal matrix M^-T up to length; normalized after).
function transpose3(m: number[]): Float64Array {
  return Float64Array.from([m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]]);
}
