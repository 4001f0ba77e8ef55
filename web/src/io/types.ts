// Shared data types of the I/O layer (docs/contracts.md, units: metres, +Y up, body faces +Z).
// Plain typed arrays so that the same data goes to the WASM core, the viewer and the CLI.

/** A contiguous run of triangles that forms one garment piece (an OBJ o/g group, a glTF primitive). */
export interface MeshPiece {
  name: string;
  firstTriangle: number;
  triangleCount: number;
}

/** A triangle mesh. Vertex i is positions[3i..3i+2]; triangle t is indices[3t..3t+2]. */
export interface MeshData {
  positions: Float64Array; // xyz, metres
  indices: Uint32Array; // triangles
  pieces?: MeshPiece[];
}

/** A skeleton, parents before children (parents[i] < i, -1 for a root). */
export interface SkeletonData {
  names: string[];
  parents: Int32Array;
  heads: Float64Array; // 3 per joint: the joint = head of its bone, metres
  tails: Float64Array; // 3 per joint: end of the bone, always filled
  /**
   * Optional, per joint: how a tail that was not given was found (fillTails): TAIL_GIVEN, the
   * index of the joint whose head it is, TAIL_CONTINUES_PARENT or TAIL_AT_HEAD. Absent: all given.
   */
  tailFrom?: Int32Array;
  /** Optional, 4 per joint: global rotation of the bone against the rest pose, quaternion x,y,z,w. */
  rotations?: Float64Array;
}

/** Bad user input: `message` is one line that says what is wrong and where (file, line). */
export class InputError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'InputError';
  }
}

/** What the file readers accept: text, or the raw bytes of a file. */
export type FileInput = string | Uint8Array | ArrayBuffer;

/** A rigged body in its bind pose: vertex positions and the skeleton's joints and tails. */
export interface BindPose {
  positions: Float64Array;
  heads: Float64Array;
  tails: Float64Array;
}

/** How one primitive of a written GLB maps to the fit mesh. */
export interface GarmentPrimitiveMap {
  /** Index of the mesh in the written document (glTF `meshes[]` order). */
  mesh: number;
  /** Index of the primitive in that mesh. */
  primitive: number;
  /** Per vertex of the primitive, its vertex in the fit mesh. */
  fitVertex: Uint32Array;
  /** 16, column-major: the world matrix of the node that holds the mesh (fit space = world). */
  world: number[];
}
