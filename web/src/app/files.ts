// Reading the user's files into inputs: a body (rigged glTF, or OBJ + skeleton JSON) or a
// garment (OBJ or glTF; a .gltf may come with its .bin files). Every failure is an
// InputError with one line naming the file; the caller shows it and keeps the previous inputs.
import { garmentResources, readGarmentDocument } from '../io/garment_document';
import { gltfExternalUris, type BindPose, type BodySkin } from '../io/gltf';
import { checkMesh } from '../io/mesh_check';
import { readMesh, type ReadMeshResult } from '../io/read_mesh';
import { checkSkeletonFitsBody, parseSkeletonJson } from '../io/skeleton';
import { InputError, type MeshData, type SkeletonData } from '../io/types';
import { bodyInMetres, garmentInMetres } from '../io/units';
import type { BodyInput, GarmentInput } from '../editor/work';

const MESH = /\.(obj|glb|gltf)$/i;

export function extension(name: string): string {
  return (/\.([^.]+)$/.exec(name)?.[1] ?? '').toLowerCase();
}

/** The file name a URI in a file names (its last part, decoded). */
function fileName(uri: string): string {
  return decodeURIComponent(uri).split(/[\\/]/).pop() ?? uri;
}

function baseName(name: string): string {
  return name.replace(/\.[^.]+$/, '');
}

async function bytesOf(f: File): Promise<Uint8Array> {
  if (f.size === 0) throw new InputError(`${f.name} is empty`);
  return new Uint8Array(await f.arrayBuffer());
}

/** Reads one mesh file; a .gltf takes its external buffers from `others` (by file name). */
async function readMeshFile(file: File, others: File[], what: string): Promise<ReadMeshResult> {
  const bytes = await bytesOf(file);
  const externalBuffers: Record<string, Uint8Array> = {};
  if (extension(file.name) === 'gltf') {
    for (const uri of gltfExternalUris(bytes, `${what} ${file.name}`)) {
      const f = others.find((o) => o.name === decodeURIComponent(uri).split('/').pop());
      if (!f) throw new InputError(`${what} ${file.name} keeps its data in '${uri}': choose that file together with the .gltf`);
      externalBuffers[uri] = await bytesOf(f);
    }
  }
  return readMesh(`${what} ${file.name}`, bytes, { externalBuffers });
}

/**
 * A body from the chosen files: one .glb/.gltf with a skin, or one .obj plus a skeleton .json
 * (a .json alone replaces the skeleton of `current`).
 */
export async function readBodyFiles(files: File[], current: BodyInput | null): Promise<{ body: BodyInput; warnings: string[] }> {
  const meshes = files.filter((f) => MESH.test(f.name));
  const jsons = files.filter((f) => extension(f.name) === 'json');
  const buffers = files.filter((f) => extension(f.name) === 'bin');
  const other = files.find((f) => !MESH.test(f.name) && !['json', 'bin'].includes(extension(f.name)));
  if (other) throw new InputError(`${other.name}: a body is a .glb/.gltf file, or an .obj with its skeleton .json`);
  if (meshes.length > 1) throw new InputError(`choose one body mesh at a time (got ${meshes.map((f) => f.name).join(', ')})`);
  if (jsons.length > 1) throw new InputError(`choose one skeleton .json at a time (got ${jsons.map((f) => f.name).join(', ')})`);
  const meshFile = meshes[0], skeletonFile = jsons[0];
  if (!meshFile && !skeletonFile) throw new InputError('no body file was given');

  const warnings: string[] = [];
  let mesh: MeshData, skeleton: SkeletonData | undefined, name: string, skin: BodySkin | undefined, bindPose: BindPose | undefined;
  if (meshFile) {
    const r = await readMeshFile(meshFile, buffers, 'body');
    name = meshFile.name;
    // One rule for units (io/units.ts): the skeleton and bind pose of the same glTF convert with the mesh.
    const inMetres = bodyInMetres(r, `body ${name}`), units = inMetres.units;
    ({ mesh, skeleton, bindPose } = inMetres);
    if (units.scale !== 1) warnings.push(units.note);
    if (units.warning) warnings.push(units.warning);
    if (units.scale === 1) skin = r.skin;
    warnings.push(...r.notes);
  } else {
    if (!current) throw new InputError(`${skeletonFile.name}: open the body mesh together with its skeleton`);
    mesh = current.mesh;
    name = current.name;
  }
  if (skeletonFile) skeleton = parseSkeletonJson(new TextDecoder().decode(await bytesOf(skeletonFile)), `body skeleton ${skeletonFile.name}`);
  if (!skeleton) {
    throw new InputError(
      extension(meshFile!.name) === 'obj'
        ? `body ${meshFile!.name} has no skeleton: choose the .obj together with its skeleton .json (both at once)`
        : `body ${meshFile!.name} has no skin (no skeleton): use a rigged glTF, or an .obj with a skeleton .json`,
    );
  }
  checkSkeletonFitsBody(skeleton, mesh.positions, skeletonFile?.name ?? name);
  warnings.push(...checkMesh(mesh, `body ${name}`).warnings);
  // A skeleton .json of its own replaces the skin's joints: nothing to rig on then.
  return { body: { name: baseName(name), mesh, skeleton, ...(skin && !skeletonFile ? { skin } : {}), ...(bindPose && !skeletonFile ? { bindPose } : {}) }, warnings };
}

/**
 * A garment from one .obj/.glb/.gltf file, read whole (its document: primitives, UVs, materials,
 * textures), plus the files it refers to chosen with it (a .gltf's buffers and images, an
 * OBJ's .mtl and textures, by file name); `body` decides its units.
 */
export async function readGarmentFiles(files: File[], body: BodyInput | null): Promise<{ garment: GarmentInput; warnings: string[] }> {
  const meshes = files.filter((f) => MESH.test(f.name));
  if (meshes.length !== 1) {
    const names = files.map((f) => f.name).join(', ');
    throw new InputError(meshes.length ? `choose one garment at a time (got ${names})` : `${names}: a garment is an .obj, .glb or .gltf file`);
  }
  const file = meshes[0];
  const what = `garment ${file.name}`;
  const others = files.filter((f) => f !== file);
  const bytes = await bytesOf(file);
  if (extension(file.name) === 'gltf') {
    for (const uri of gltfExternalUris(bytes, what)) {
      if (!others.some((o) => o.name === fileName(uri))) throw new InputError(`${what} keeps its data in '${uri}': choose that file together with the .gltf`);
    }
  }
  const resources = await garmentResources(what, bytes, async (ref) => {
    const f = others.find((o) => o.name === fileName(ref));
    return f && new Uint8Array(await f.arrayBuffer());
  });
  const document = await readGarmentDocument(what, bytes, { resources });
  const warnings = [...document.notes];
  let mesh = document.mesh, documentScale = 1;
  let objText = extension(file.name) === 'obj' ? await file.text() : undefined;
  if (body) {
    const units = garmentInMetres(mesh, what, body.mesh);
    mesh = units.mesh;
    documentScale = units.scale;
    if (units.scale !== 1) {
      warnings.push(units.note);
      // The OBJ export rewrites the original text: only when it is already in metres.
      objText = undefined;
    }
  }
  warnings.push(...checkMesh(mesh, what).warnings);
  return { garment: { name: baseName(file.name), mesh, objText, document, documentScale }, warnings };
}
