// Mesh and skeleton I/O for the CLI, the tests and the browser app. No file access here:
// callers read files and pass their text or bytes.
export * from './types';
export { parseObj, writeObj, replaceObjPositions, MAX_VERTICES } from './obj';
export type { WriteObjOptions } from './obj';
export { readGltf, writeGlb, gltfExternalUris, vertexNormals } from './gltf';
export type { ReadGltfOptions, GltfReadResult, WriteGlbOptions, GlbSkin } from './gltf';
export { parseSkeletonJson, skeletonToJson, matchSkeletons, fillTails, restPose, TAIL_CONTINUES_PARENT } from './skeleton';
export { detectUnits, UNIT_TO_METRES } from './units';
export type { LengthUnit, UnitsResult, DetectUnitsOptions } from './units';
export { checkMesh, countDegenerateTriangles } from './mesh_check';
export type { MeshCheckOptions, MeshCheckResult } from './mesh_check';
export { readMesh } from './read_mesh';
export type { ReadMeshResult } from './read_mesh';
