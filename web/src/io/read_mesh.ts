// One entry point for "a mesh file the user gave": picks the reader by extension (or content).
import { InputError, type FileInput, type MeshData, type SkeletonData } from './types';
import { parseObj } from './obj';
import { readGltf, type BindPose, type BodySkin, type ReadGltfOptions } from './gltf';
import { looksLikeGlb } from './gltf_container';

export interface ReadMeshResult {
  mesh: MeshData;
  /** From a skinned glTF. */
  skeleton?: SkeletonData;
  /** From a skinned glTF whose vertices all have weights: to rig what is fitted onto it. */
  skin?: BodySkin;
  /** From a skinned glTF: the body as modelled (its bind pose). */
  bindPose?: BindPose;
  format: 'obj' | 'gltf';
  notes: string[];
}


/**
 * `name`, or `name` with the extension its content calls for when it has none of .obj, .glb,
 * .gltf (a blob: URL, an API route): GLB by its magic, glTF JSON by its `{`, OBJ otherwise.
 */
export function withMeshExtension(name: string, input: FileInput): string {
  if (/\.(obj|glb|gltf)$/i.test(name)) return name;
  if (looksLikeGlb(input)) return `${name}.glb`;
  const head = typeof input === 'string' ? input.slice(0, 64) : new TextDecoder().decode((input instanceof Uint8Array ? input : new Uint8Array(input)).subarray(0, 64));
  return head.trimStart()[0] === '{' ? `${name}.gltf` : `${name}.obj`;
}

/** Reads an .obj, .glb or .gltf file given its name (for the format and messages) and contents. */
export function readMesh(name: string, input: FileInput, options: ReadGltfOptions = {}): ReadMeshResult {
  const ext = (/\.([^./\\]+)$/.exec(name)?.[1] ?? '').toLowerCase();
  if (ext === 'glb' || ext === 'gltf' || looksLikeGlb(input)) {
    const r = readGltf(input, name, options);
    const out: ReadMeshResult = { mesh: r.mesh, format: 'gltf', notes: r.notes };
    if (r.skeleton) out.skeleton = r.skeleton;
    if (r.skin) out.skin = r.skin;
    if (r.bindPose) out.bindPose = r.bindPose;
    return out;
  }
  if (ext === 'obj') return { mesh: parseObj(input, name), format: 'obj', notes: [] };
  throw new InputError(`${name}: unsupported mesh format '${ext ? '.' + ext : '(no extension)'}' (use .obj, .glb or .gltf)`);
}
