// The typed wrapper over the WASM boundary (wasm-core/src/boundary.cpp): the only code that
// touches the Emscripten module. Inputs are copied into the heap, outputs copied out into fresh
// typed arrays, and heap views are re-created after every call (the heap may grow).
import type { GarmentFitModule } from './wasm/garment_fit_core.mjs';
import type { BindPose, MeshData, SkeletonData } from '../io/types';
import { restPose } from './rest_pose';

// The status codes of the C API, by number: gf::Status in wasm-core/src/types.h, in its order
// (npm run check:core checks the two agree).
export const STATUS_NAMES = [
  'ok', 'invalid_argument', 'degenerate_input', 'no_overlap', 'not_ready', 'solver_failed',
  'out_of_memory', 'internal',
] as const;
export type StatusName = (typeof STATUS_NAMES)[number];
/** The code of a status, by name. */
export const STATUS = Object.fromEntries(STATUS_NAMES.map((name, code) => [name, code])) as Record<StatusName, number>;

/** A failure reported by the core: a status code and a one-line message. */
export class CoreError extends Error {
  readonly code: number;
  readonly status: StatusName;
  constructor(code: number, message: string) {
    super(message);
    this.name = 'CoreError';
    this.code = code;
    this.status = STATUS_NAMES[code] ?? 'internal';
  }
}

// The stages gf_run takes, by number: gf::Stage in wasm-core/src/fit.h, in its order (checked by
// npm run check:core).
export const STAGES = ['prepare', 'align', 'adjust', 'metrics'] as const;
export type Stage = (typeof STAGES)[number];

export interface FitReport {
  /** The garment-fit version (package.json's) that made the fit; set by the library and the CLI. */
  version?: string;
  timings_ms: Record<string, number>;
  counts: Record<string, number>;
  metrics?: {
    garment_inside_body: number;
    body_outside_garment: number;
    body_covered_vertices: number;
    /** The part of body_outside_garment where the garment runs under the skin (real
     *  poke-through); the rest lies beyond a folded edge (a hand past a cuff). */
    body_poking_through: number;
    edge_strain_mean: number;
    edge_strain_p95: number;
    /** Faces whose normal turned by 90 degrees or more in world space (a posed limb counts). */
    flipped_faces: number;
    /** Faces turned over against the cloth around them: folds, spikes, inverted patches. */
    flipped_faces_local: number;
    /** Garment edges through a body triangle (an under layer counts as body) of its outer
     *  surface: skin buried inside another part of the body (an arm pressed into the torso)
     *  is not tested. */
    body_crossing_edges: number;
    /** Garment edges through buried body triangles only (they lie inside the body). */
    body_crossing_edges_buried: number;
    /** Body vertices inside another part of the body: not counted as covered skin. */
    body_buried_vertices: number;
    /** Garment edges through a garment triangle that the garment as designed did not cross. */
    self_crossing_edges_new: number;
    gap_median_mm: number;
    loading_contact_mm: number;
    loading_vertices: number;
  };
  girths?: { body_cm: number; before_cm: number; after_cm: number; target_cm: number }[];
  /** The physically based drape after the fit (option `drape`; wasm-core/src/drape.h). */
  drape?: DrapeReport;
  /** Things the user should know that did not stop the fit (e.g. no default regions). */
  warnings: string[];
  stages_done: number;
}

/** What the drape did: steps to rest (or a cap), time, what moves at the end, crossings. */
export interface DrapeReport {
  steps: number;
  ms: number;
  max_step_ms: number;
  precompute_ms: number;
  /** Max vertex speed below rest_speed_m_s and kinetic energy below rest_kinetic_j. */
  at_rest: boolean;
  residual_speed_m_s: number;
  residual_motion_mm: number;
  kinetic_energy_j: number;
  rest_speed_m_s: number;
  rest_kinetic_j: number;
  step_cap: number;
  time_cap_ms: number;
  body_crossing_edges_before: number;
  body_crossing_edges_after: number;
  /** Cloth edges through cloth triangles that the garment as designed does not have. */
  self_crossing_edges_before: number;
  self_crossing_edges_after: number;
  vertices_inside_before: number;
  vertices_inside_after: number;
  moves_taken_back: number;
  /** Of moves_taken_back, those the self-crossing guard took back (the rest: the body's). */
  moves_taken_back_self: number;
  /** Where the steps' time went (ms, all steps): local/global solve, contact, body-crossing edge tests, self-crossing guard. */
  solve_ms: number;
  contact_ms: number;
  body_guard_ms: number;
  self_guard_ms: number;
  /** Non-zeros in L of the system matrix's LDLT; bending is in that matrix only where it is stiff. */
  factor_nonzeros: number;
  bending_in_matrix: boolean;
  /** The metrics of the fit before the drape (the report's `metrics` are after it). */
  metrics_before: NonNullable<FitReport['metrics']>;
}

/** Where a drape stepped from outside stands (FitSession.drapeStep). */
export interface DrapeFrame {
  /** Garment positions now, in the input's vertex order. */
  positions: Float64Array;
  /** Steps since the drape started. */
  steps: number;
  /** At rest, or the session's step or time cap reached: nothing more to step. */
  done: boolean;
  atRest: boolean;
  /** The largest vertex speed now (m/s). */
  speed_m_s: number;
  /** The longest step so far (ms). */
  maxStep_ms: number;
}

export interface EmbeddedSkeleton {
  heads: Float64Array;
  tails: Float64Array;
  /** 1 where the joint's embedding line hit the garment (§4.1), 0 for a free joint. */
  constrained: Uint8Array;
  /**
   * Per joint, 0..1, of the automatic skeleton: how surely the garment surrounds the joint (0: a
   * wrist past a short sleeve). Absent for a skeleton given or dragged by hand.
   */
  confidence?: Float64Array;
}

/** Linear blend skin weights: 4 joint indices and 4 weights (summing to 1) per vertex. */
export interface SkinWeights {
  joints: Uint16Array;
  weights: Float32Array;
}

export interface Plane {
  point: [number, number, number];
  normal: [number, number, number];
}

export type GirthTarget =
  | { plane: Plane; kind: 'none' }
  | { plane: Plane; kind: 'length'; value_m: number }
  | { plane: Plane; kind: 'ease'; value_m: number }
  | { plane: Plane; kind: 'control_points'; control: Float64Array };

export interface GirthCurve {
  control: Float64Array;
  garment_m: number;
  body_m: number;
}

const GIRTH_KINDS = { none: 0, length: 1, ease: 2, control_points: 3 } as const;
export const GIRTH_CONTROL_POINTS = 16;

type Input = Float64Array | Float32Array | Uint32Array | Int32Array | Uint8Array;

/** One fitting session: a body, a garment and everything cached between edits. */
export class FitSession {
  private handle: number;
  private bodyVertices = 0;
  private joints = 0;
  /** The body skeleton turned back to its rest pose (when it says how it is posed). */
  private bodyRest: { heads: Float64Array; tails: Float64Array } | null = null;
  private bodyBind: BindPose | null = null;

  constructor(private readonly m: GarmentFitModule) {
    this.handle = m._gf_session_create();
    if (!this.handle) this.fail(7);
  }

  setBody(mesh: MeshData): void {
    this.callMesh('_gf_set_body', mesh);
    this.bodyVertices = mesh.positions.length / 3;
    this.bodyBind = null;
  }

  /**
   * The body and its skeleton in their bind pose (a rigged glTF's), for autoGarmentSkeleton():
   * a garment is matched to the body as it was modelled, not as it is posed (set after setBody).
   */
  setBodyBindPose(bind: BindPose | null): void {
    if (bind) {
      checkLength(bind.positions, 3 * this.bodyVertices, 'bind pose positions');
      checkLength(bind.heads, 3 * this.joints, 'bind pose joints');
      checkLength(bind.tails, 3 * this.joints, 'bind pose tails');
    }
    this.bodyBind = bind;
  }

  setBodySkeleton(s: SkeletonData): void {
    const n = s.parents.length;
    checkLength(s.heads, 3 * n, 'skeleton heads');
    checkLength(s.tails, 3 * n, 'skeleton tails');
    if (s.rotations) checkLength(s.rotations, 4 * n, 'skeleton rotations');
    this.call((a) =>
      this.m._gf_set_body_skeleton(this.handle, a.put(Int32Array.from(s.parents)), a.put(f64(s.heads)),
        a.put(f64(s.tails)), n, a.putString(s.names.join('\n')), s.rotations ? a.put(f64(s.rotations)) : 0),
    );
    this.joints = n;
    this.bodyRest = restPose(s);
  }

  addUnderLayer(mesh: MeshData): void {
    this.callMesh('_gf_add_under_layer', mesh);
  }

  clearUnderLayers(): void {
    this.call(() => this.m._gf_clear_under_layers(this.handle));
  }

  setGarment(mesh: MeshData): void {
    this.callMesh('_gf_set_garment', mesh);
  }

  setGarmentSkeleton(heads: ArrayLike<number>, tails: ArrayLike<number>): void {
    const n = heads.length / 3;
    checkLength(tails, heads.length, 'garment skeleton tails');
    this.call((a) => this.m._gf_set_garment_skeleton(this.handle, a.put(f64(heads)), a.put(f64(tails)), n));
  }

  /**
   * The automatic garment skeleton: a scaled, placed and embedded copy of the body's, taken in
   * the body's rest pose when its skeleton says how it is posed (a garment is made at rest).
   */
  autoGarmentSkeleton(): EmbeddedSkeleton {
    const bind = this.bodyBind, rest = bind ?? this.bodyRest;
    this.call((a) => rest
      ? this.m._gf_auto_garment_skeleton(this.handle, a.put(f64(rest.heads)), a.put(f64(rest.tails)), this.joints,
        bind ? a.put(f64(bind.positions)) : 0, bind ? this.bodyVertices : 0)
      : this.m._gf_auto_garment_skeleton(this.handle, 0, 0, 0, 0, 0));
    return this.garmentSkeleton();
  }

  /** Embeds dragged joints along the view direction (§4.1) and makes them the garment skeleton. */
  embedGarmentSkeleton(heads: ArrayLike<number>, tails: ArrayLike<number>, view: [number, number, number]): EmbeddedSkeleton {
    const n = heads.length / 3;
    this.call((a) =>
      this.m._gf_embed_garment_skeleton(this.handle, a.put(f64(heads)), a.put(f64(tails)), n, a.put(Float64Array.from(view))),
    );
    return this.garmentSkeleton();
  }

  garmentSkeleton(): EmbeddedSkeleton {
    const n = this.joints;
    let out!: EmbeddedSkeleton;
    this.call((a) => {
      const h = a.alloc(24 * n), t = a.alloc(24 * n), c = a.alloc(n);
      const status = this.m._gf_get_garment_skeleton(this.handle, h, t, c, n);
      out = { heads: a.getF64(h, 3 * n), tails: a.getF64(t, 3 * n), constrained: a.getU8(c, n) };
      return status;
    });
    const confidence = this.garmentSkeletonConfidence();
    if (confidence) out.confidence = confidence;
    return out;
  }

  /** Per joint confidence of the automatic garment skeleton (see EmbeddedSkeleton), or null. */
  garmentSkeletonConfidence(): Float64Array | null {
    // A core built before confidences (the eval's --core-wasm, for a before/after) has none.
    if (typeof this.m._gf_get_garment_skeleton_confidence !== 'function') return null;
    const n = this.joints;
    let out!: Float64Array;
    this.call((a) => {
      const p = a.alloc(8 * n);
      const status = this.m._gf_get_garment_skeleton_confidence(this.handle, p, n);
      out = a.getF64(p, n);
      return status;
    });
    return n > 0 && out[0] >= 0 ? out : null;
  }

  /** Per-body-vertex loading coefficients in [0, 1]; null restores the default regions. */
  setRegions(t: ArrayLike<number> | null): void {
    if (t) checkLength(t, this.bodyVertices, 'region values');
    this.call((a) => this.m._gf_set_regions(this.handle, t ? a.put(f64(t)) : 0, t ? t.length : 0));
  }

  regions(): Float64Array {
    const n = this.bodyVertices;
    let out!: Float64Array;
    this.call((a) => {
      const p = a.alloc(8 * n);
      const status = this.m._gf_get_regions(this.handle, p, n);
      out = a.getF64(p, n);
      return status;
    });
    return out;
  }

  setOption(name: string, value: number): void {
    this.call((a) => this.m._gf_set_option(this.handle, a.putString(name), value));
  }

  setGirths(girths: GirthTarget[]): void {
    const n = girths.length, k = GIRTH_CONTROL_POINTS;
    const planes = new Float64Array(6 * n), kinds = new Int32Array(n), values = new Float64Array(n);
    const controls = new Float64Array(3 * k * n);
    girths.forEach((g, i) => {
      planes.set([...g.plane.point, ...g.plane.normal], 6 * i);
      kinds[i] = GIRTH_KINDS[g.kind];
      if (g.kind === 'length' || g.kind === 'ease') values[i] = g.value_m;
      if (g.kind === 'control_points') {
        checkLength(g.control, 3 * k, 'girth control points');
        controls.set(g.control, 3 * k * i);
      }
    });
    this.call((a) =>
      this.m._gf_set_girths(this.handle, a.put(planes), a.put(kinds), a.put(values), a.put(controls), k, n),
    );
  }

  /** The girth curve of the current result in a plane, with garment and body girths (m). */
  girthCurve(plane: Plane): GirthCurve {
    const k = GIRTH_CONTROL_POINTS;
    let out!: GirthCurve;
    this.call((a) => {
      const c = a.alloc(24 * k), l = a.alloc(16);
      const status = this.m._gf_girth_curve(this.handle, a.put(Float64Array.from([...plane.point, ...plane.normal])), k, c, l);
      const lengths = a.getF64(l, 2);
      out = { control: a.getF64(c, 3 * k), garment_m: lengths[0], body_m: lengths[1] };
      return status;
    });
    return out;
  }

  /** Runs every stage up to `stage` that is not up to date (edits re-run only what they affect). */
  run(stage: Stage = 'metrics'): void {
    this.call(() => this.m._gf_run(this.handle, STAGES.indexOf(stage)));
  }

  /** Garment positions after the last stage run, in the input's vertex order. */
  result(): Float64Array {
    const n = this.m._gf_garment_vertex_count(this.handle);
    let out!: Float64Array;
    this.call((a) => {
      const p = a.alloc(24 * Math.max(n, 0));
      const status = this.m._gf_get_result(this.handle, p, n);
      out = a.getF64(p, 3 * n);
      return status;
    });
    return out;
  }

  /**
   * Skin weights of the current result from the body's (4 joints and 4 weights per vertex, joint
   * indices into the body skeleton), so that the fitted garment animates with the body's rig.
   */
  skinWeights(body: SkinWeights): SkinWeights {
    const nb = body.joints.length / 4;
    checkLength(body.weights, 4 * nb, 'body skin weights');
    const n = this.m._gf_garment_vertex_count(this.handle);
    let out!: SkinWeights;
    this.call((a) => {
      const j = a.alloc(16 * Math.max(n, 0)), w = a.alloc(32 * Math.max(n, 0));
      const status = this.m._gf_skin_weights(this.handle, a.put(Int32Array.from(body.joints)), a.put(f64(body.weights)), nb, j, w, n);
      out = { joints: new Uint16Array(new Int32Array(this.m.HEAPU8.buffer.slice(j, j + 16 * n))), weights: Float32Array.from(a.getF64(w, 4 * n)) };
      return status;
    });
    return out;
  }

  /** The metrics (docs/metrics.md) of any positions of the garment (input vertex order) on the body,
   *  e.g. the garment as designed or another tool's fit, on the same scale as report().metrics. */
  measure(positions: Float64Array | Float32Array): NonNullable<FitReport['metrics']> {
    if (positions.length % 3 !== 0) throw new CoreError(STATUS.invalid_argument, 'positions length is not a multiple of 3');
    this.call((a) => this.m._gf_measure(this.handle, a.put(f64(positions)), positions.length / 3));
    return JSON.parse(this.m.UTF8ToString(this.m._gf_measured_json())) as NonNullable<FitReport['metrics']>;
  }

  /**
   * Starts a drape of the fit (fitting first if needed), to step from outside: the app shows
   * the garment settling. The options `drape_steps` and `drape_time_ms` cap it.
   */
  drapeStart(): void {
    this.call(() => this.m._gf_drape_start(this.handle));
  }

  /** Steps the started drape: up to `steps` steps or `maxMs` ms, whichever comes first. */
  drapeStep(steps: number, maxMs: number): DrapeFrame {
    const n = this.m._gf_garment_vertex_count(this.handle);
    let out!: DrapeFrame;
    this.call((a) => {
      const p = a.alloc(24 * Math.max(n, 0)), st = a.alloc(8 * 5);
      const status = this.m._gf_drape_step(this.handle, Math.floor(steps), maxMs, p, n, st);
      const s = a.getF64(st, 5);
      out = { positions: a.getF64(p, 3 * n), steps: s[0], done: s[1] === 1, atRest: s[2] === 1, speed_m_s: s[3], maxStep_ms: s[4] };
      return status;
    });
    return out;
  }

  /** Keeps the drape: its positions become the result (and the report's `drape`). */
  drapeFinish(): void {
    this.call(() => this.m._gf_drape_finish(this.handle));
  }

  /** Drops the drape (started or kept): the result is the fit again. */
  drapeDiscard(): void {
    this.call(() => this.m._gf_drape_discard(this.handle));
  }

  report(): FitReport {
    return JSON.parse(this.m.UTF8ToString(this.m._gf_report_json(this.handle))) as FitReport;
  }

  dispose(): void {
    if (this.handle) this.m._gf_session_destroy(this.handle);
    this.handle = 0;
  }

  private callMesh(fn: '_gf_set_body' | '_gf_set_garment' | '_gf_add_under_layer', mesh: MeshData): void {
    if (mesh.positions.length % 3 !== 0) throw new CoreError(STATUS.invalid_argument, 'positions length is not a multiple of 3');
    if (mesh.indices.length % 3 !== 0) throw new CoreError(STATUS.invalid_argument, 'indices length is not a multiple of 3');
    this.call((a) =>
      this.m[fn](this.handle, a.put(f64(mesh.positions)), mesh.positions.length / 3,
        a.put(Uint32Array.from(mesh.indices)), mesh.indices.length / 3),
    );
  }

  // Runs one boundary call with a scratch allocator whose blocks are freed afterwards.
  private call(f: (a: HeapScratch) => number): void {
    if (!this.handle) throw new CoreError(STATUS.invalid_argument, 'the session was disposed');
    const a = new HeapScratch(this.m);
    let status: number;
    try {
      status = f(a);
    } finally {
      a.free();
    }
    if (status !== STATUS.ok) this.fail(status);
  }

  private fail(status: number): never {
    throw new CoreError(status, this.m.UTF8ToString(this.m._gf_last_error()) || STATUS_NAMES[status] || 'error');
  }
}

/** The loaded core: creates sessions. */
export class GarmentFitCore {
  constructor(private readonly m: GarmentFitModule) {}
  createSession(): FitSession {
    return new FitSession(this.m);
  }
  /**
   * The weights of the `controlPoints` control points of a closed girth curve at `samples`
   * points evenly in parameter (row by row): see GirthCurveSampler (girth_sampler.ts).
   */
  girthCurveWeights(controlPoints: number, samples: number): Float64Array {
    const a = new HeapScratch(this.m);
    try {
      const out = a.alloc(8 * controlPoints * samples);
      const status = this.m._gf_girth_curve_weights(controlPoints, samples, out);
      if (status !== STATUS.ok) throw new CoreError(status, this.m.UTF8ToString(this.m._gf_last_error()) || STATUS_NAMES[status] || 'error');
      return a.getF64(out, controlPoints * samples);
    } finally {
      a.free();
    }
  }
  /** Signed distances to `mesh` (the body), for the heat map: see DistanceField. */
  createDistanceField(mesh: MeshData): DistanceField {
    return new DistanceField(this.m, mesh);
  }
  /** Bytes of WASM memory the module holds now (it grows, never shrinks): its peak so far. */
  memoryBytes(): number {
    return this.m.HEAPU8.buffer.byteLength;
  }
}

class HeapScratch {
  private blocks: number[] = [];
  constructor(private readonly m: GarmentFitModule) {}
  alloc(bytes: number): number {
    const p = this.m._malloc(Math.max(bytes, 8)) >>> 0;
    if (!p) throw new CoreError(STATUS.out_of_memory, `out of memory allocating ${bytes} bytes`);
    this.blocks.push(p);
    return p;
  }
  put(data: Input): number {
    const p = this.alloc(data.byteLength);
    new Uint8Array(this.m.HEAPU8.buffer, p, data.byteLength).set(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    return p;
  }
  putString(s: string): number {
    const n = this.m.lengthBytesUTF8(s) + 1;
    const p = this.alloc(n);
    this.m.stringToUTF8(s, p, n);
    return p;
  }
  getF64(p: number, n: number): Float64Array {
    return new Float64Array(this.m.HEAPU8.buffer.slice(p, p + 8 * n));
  }
  getU8(p: number, n: number): Uint8Array {
    return new Uint8Array(this.m.HEAPU8.buffer.slice(p, p + n));
  }
  free(): void {
    for (const p of this.blocks) this.m._free(p);
    this.blocks = [];
  }
}

function f64(a: ArrayLike<number>): Float64Array {
  return a instanceof Float64Array ? a : Float64Array.from(a);
}


function checkLength(a: ArrayLike<number>, n: number, what: string): void {
  if (a.length !== n) throw new CoreError(STATUS.invalid_argument, `${what}: expected ${n} values, got ${a.length}`);
}

/**
 * Signed distance of points to a mesh (negative inside), by the core's inside test
 * (gf_distance_field_*): built once per mesh, queried after every fit. The app's heat map
 * colours the fitted garment by it.
 */
export class DistanceField {
  private handle: number;
  constructor(private readonly m: GarmentFitModule, mesh: MeshData) {
    if (mesh.positions.length % 3 !== 0) throw new CoreError(STATUS.invalid_argument, 'positions length is not a multiple of 3');
    if (mesh.indices.length % 3 !== 0) throw new CoreError(STATUS.invalid_argument, 'indices length is not a multiple of 3');
    const a = new HeapScratch(m);
    try {
      this.handle = m._gf_distance_field_create(a.put(f64(mesh.positions)), mesh.positions.length / 3, a.put(Uint32Array.from(mesh.indices)), mesh.indices.length / 3);
    } finally {
      a.free();
    }
    if (this.handle <= 0) throw new CoreError(-this.handle, m.UTF8ToString(m._gf_last_error()) || 'the distance field could not be built');
  }

  /** Distances (m) of `points` (xyz each), in [-cap_m, cap_m]; a point with no surface within cap_m gets +cap_m ("far"). */
  signedDistances(points: Float64Array, cap_m: number): Float32Array {
    if (!this.handle) throw new CoreError(STATUS.invalid_argument, 'the distance field was disposed');
    if (points.length % 3 !== 0) throw new CoreError(STATUS.invalid_argument, 'points length is not a multiple of 3');
    const n = points.length / 3;
    const a = new HeapScratch(this.m);
    let out: Float32Array, status: number;
    try {
      const o = a.alloc(4 * n);
      status = this.m._gf_distance_field_query(this.handle, a.put(points), n, cap_m, o);
      out = new Float32Array(this.m.HEAPU8.buffer.slice(o, o + 4 * n));
    } finally {
      a.free();
    }
    if (status !== STATUS.ok) throw new CoreError(status, this.m.UTF8ToString(this.m._gf_last_error()) || STATUS_NAMES[status] || 'error');
    return out;
  }

  dispose(): void {
    if (this.handle > 0) this.m._gf_distance_field_destroy(this.handle);
    this.handle = 0;
  }
}
