// Mesh and skeleton I/O for the CLI, the tests and the browser app. No file access here:
// callers read files and pass their text or bytes.
export * from './types';
export { parseObj, writeObj, replaceObjPositions, MAX_VERTICES } from './obj';
export type { WriteObjOptions } from './obj';
export { readGltf, gltfExternalUris } from './gltf';
export type { ReadGltfOptions, GltfReadResult } from './gltf';
export { writeGlb } from './glb_write';
export type { WriteGlbOptions, GlbSkin } from './glb_write';
export { vertexNormals } from './normals';
export { parseSkeletonJson, skeletonToJson, matchSkeletons, fillTails, TAIL_CONTINUES_PARENT } from './skeleton';
export { detectUnits, UNIT_TO_METRES } from './units';
export type { LengthUnit, UnitsResult, DetectUnitsOptions } from './units';
export { checkMesh, countDegenerateTriangles } from './mesh_check';
export type { MeshCheckOptions, MeshCheckResult } from './mesh_check';
export { readMesh } from './read_mesh';
export type { ReadMeshResult } from './read_mesh';
