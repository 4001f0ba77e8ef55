// The work being edited: the inputs, and every edit of the fit (garment skeleton, loading
// regions, girths). Everything else (the fitted result, metrics) is derived by the core.
// Arrays here are never mutated in place: an edit replaces them (history keeps the old ones).
import type { EmbeddedSkeleton, GirthCurve, Plane } from '../core/core';
import type { BindPose, BodySkin } from '../io/gltf';
import type { MeshData, SkeletonData } from '../io/types';
import type { GarmentDocument } from '../io/garment_document';

export interface BodyInput {
  name: string;
  mesh: MeshData;
  skeleton: SkeletonData;
  /** Id of a built-in demo body (public/demo/index.json), if it is one. */
  demoId?: string;
  /** The glTF's rig, when the body is a skinned glTF in metres: a GLB export is rigged on it. */
  skin?: BodySkin;
  /** A skinned glTF body as modelled (in metres): the automatic garment skeleton is found on it. */
  bindPose?: BindPose;
}

export interface GarmentInput {
  name: string;
  mesh: MeshData;
  /** True for the generated demo garment. */
  demo?: boolean;
  /** The original OBJ text, when the garment came from one: the OBJ export keeps its UVs and groups. */
  objText?: string;
  /**
   * The garment's file with all it has (primitives, UVs, materials, textures): shown with its
   * look, and what the GLB export writes. `mesh` is its fit mesh (in metres: see documentScale).
   */
  document?: GarmentDocument;
  /** Metres per unit of `document` (1 unless the file was converted to metres). */
  documentScale?: number;
}

/** A girth: a cutting plane on the garment and, once edited, target control points in it. */
export interface Girth {
  id: number;
  plane: Plane;
  /** Orientation of the plane in degrees: tilt about X (front/back) and about Z (sideways). */
  tilt_deg: [number, number];
  /** Edited target control points (16 x 3), or null while the girth only measures. */
  target: Float64Array | null;
}

/** The edits a command can change; each maps to one input of the fit session. */
export interface Edits {
  garmentSkeleton: EmbeddedSkeleton | null;
  /** Per-body-vertex loading coefficients; null = the core's defaults. */
  regions: Float64Array | null;
  girths: Girth[];
}

export type EditSlice = keyof Edits;

export interface Work extends Edits {
  body: BodyInput | null;
  garment: GarmentInput | null;
  /**
   * The result is the fit draped (the app's Drape, kept). Not an edit: the drape is made from
   * the fit, so opening the work again drapes its fit again.
   */
  draped?: boolean;
}

/** What the girth editor last measured for a girth (from the core, on the current result). */
export interface GirthMeasure {
  curve: GirthCurve;
  /** Length (m) of the curve the handles show (the target once edited). */
  shown_m: number;
}

export function emptyWork(): Work {
  return { body: null, garment: null, garmentSkeleton: null, regions: null, girths: [] };
}
