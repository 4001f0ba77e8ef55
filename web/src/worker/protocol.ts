// Messages between the page and the fit worker. One request, one reply (same id); a fit also
// sends progress messages per stage before its reply. Typed arrays travel as transfers.
import type { EmbeddedSkeleton, FitReport, GirthCurve, GirthTarget, Plane, SkinWeights, Stage } from '../core/core';
import type { BindPose } from '../io/gltf';
import type { MeshData, SkeletonData } from '../io/types';

export type FitRequestBody =
  | { op: 'setBody'; mesh: MeshData; skeleton: SkeletonData; bindPose?: BindPose }
  | { op: 'setGarment'; mesh: MeshData }
  | { op: 'setGarmentSkeleton'; heads: Float64Array; tails: Float64Array }
  | { op: 'autoSkeleton' }
  | { op: 'embedSkeleton'; heads: Float64Array; tails: Float64Array; view: [number, number, number] }
  | { op: 'garmentSkeleton' }
  | { op: 'setRegions'; t: Float64Array | null }
  | { op: 'regions' }
  | { op: 'setGirths'; girths: GirthTarget[] }
  | { op: 'girthCurve'; plane: Plane }
  | { op: 'fit'; stage: Stage }
  /** The metrics stage alone, on the last fit (run after its result is shown). */
  | { op: 'metrics' }
  /** Brings the session's stages up to `stage` without returning a result (after a kept fit is shown). */
  | { op: 'run'; stage: Stage }
  /** Skin weights of the last fit from the body's (for a rigged export). */
  | { op: 'skinWeights'; body: SkinWeights }
  /** The core's weights for drawing and measuring girth curves (core/girth_sampler.ts). */
  | { op: 'girthCurveWeights'; controlPoints: number; samples: number }
  /**
   * Drapes the fit live: sends a frame message about every `frameMs` until the garment is at
   * rest or a cap, then keeps the drape as the result and replies with it (metrics after the
   * drape); replies null when a drapeCancel stopped it (the fit is the result again).
   */
  | { op: 'drape'; frameMs: number }
  /** Stops the drape request `drape`; answered at once, not after the requests queued before it. */
  | { op: 'drapeCancel'; drape: number }
  /** Drops a kept drape: the session's result is the fit again. */
  | { op: 'drapeDiscard' }
  /**
   * A joint drag's preview: the dragged skeleton embedded and the garment aligned to it exactly,
   * the last adjustment carried along (worker/adjustment_carry.ts); `complete`: adjusted too
   * (the drag paused). `heat`: with the heat map's distances (else null: the map is not shown).
   * Leaves the session on that skeleton (the release then sets it again).
   */
  | { op: 'preview'; heads: Float64Array; tails: Float64Array; view: [number, number, number]; complete: boolean; heat: boolean };

export type FitRequest = FitRequestBody & { id: number };

/** What a fit returns: garment positions, per-vertex signed distance to the body, the report. */
export interface FitOutput {
  positions: Float64Array;
  /** Unit vertex normals of the fitted garment, for display (computed in the worker). */
  normals: Float32Array;
  /** Signed distance (m) of each garment vertex to the body: < 0 inside, clamped to ±distanceCap_m. */
  distance: Float32Array;
  distanceCap_m: number;
  report: FitReport;
  /** Wall time of this request inside the worker (ms). */
  worker_ms: number;
}

/** What a preview returns: the garment as a fit does, and whether it is the complete fit. */
export interface PreviewOutput {
  positions: Float64Array;
  normals: Float32Array;
  distance: Float32Array | null;
  distanceCap_m: number;
  complete: boolean;
  worker_ms: number;
}

/** One frame of a live drape: the garment now (normals for display) and where the drape stands. */
export interface DrapeFrameMessage {
  positions: Float64Array;
  normals: Float32Array;
  steps: number;
  atRest: boolean;
  /** The largest vertex speed now (m/s). */
  speed_m_s: number;
  /** The longest step so far (ms). */
  maxStep_ms: number;
  /** Since the drape began, in the worker (ms). */
  elapsed_ms: number;
}

/** The value each request resolves to. */
export interface FitReplies {
  setBody: null;
  setGarment: null;
  setGarmentSkeleton: null;
  autoSkeleton: EmbeddedSkeleton;
  embedSkeleton: EmbeddedSkeleton;
  garmentSkeleton: EmbeddedSkeleton;
  setRegions: null;
  regions: Float64Array;
  setGirths: null;
  girthCurve: GirthCurve;
  fit: FitOutput;
  metrics: FitReport;
  run: null;
  skinWeights: SkinWeights;
  girthCurveWeights: Float64Array;
  drape: FitOutput | null;
  drapeCancel: null;
  drapeDiscard: null;
  preview: PreviewOutput;
}

export type FitResponse =
  | { id: number; kind: 'ok'; value: unknown }
  | { id: number; kind: 'error'; message: string; status: string }
  | { id: number; kind: 'progress'; stage: Stage; phase: 'start' | 'end'; ms: number }
  | { id: number; kind: 'frame'; frame: DrapeFrameMessage };
