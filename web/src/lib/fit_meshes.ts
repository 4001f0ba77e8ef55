// One fit of parsed inputs through a FitSession: checks, units, skeletons, side inputs, the run.
// Shared by the CLI (files in, files out) and the library's workers (bytes or URLs in, typed
// arrays out), so that both fit the same way.
import type { FitReport, GarmentFitCore, GirthTarget, SkinWeights, Stage } from '../core/core';
import type { BindPose, GltfRig } from '../io/gltf';
import { writeGarmentGlb, type GarmentDocument } from '../io/garment_document';
import { garmentSkin } from '../io/garment_rig';
import { checkMesh, usedVertices, withUnusedVertices, withoutUnusableFaces } from '../io/mesh_check';
import { matchSkeletons } from '../io/skeleton';
import type { MeshData, SkeletonData } from '../io/types';
import { normaliseUnits } from '../cli/units';
import { version } from '../version';
import { runStages, type StageListener } from '../core/run_stages';

/** A mesh with the name used in messages ("garment dress.obj"). */
export interface NamedMesh {
  mesh: MeshData;
  name: string;
}

export interface FitMeshesInput {
  body: NamedMesh;
  bodySkeleton: SkeletonData;
  garment: NamedMesh;
  /** The garment skeleton S_G: given, 'auto' (placed from the body's, §4.1) or 'body' (a copy of S_H). */
  garmentSkeleton: SkeletonData | 'auto' | 'body';
  /** Per-body-vertex loading coefficients (§5.1); absent: the defaults from the skeleton. */
  regions?: Float64Array | null;
  girths?: GirthTarget[];
  /** Already fitted garments that become part of the body (§6). */
  under?: NamedMesh[];
  /** 'align' stops after global alignment. */
  stages?: 'align' | 'all';
  /** Core options by name (e.g. voxel_size_m). */
  coreOptions?: Record<string, number>;
  /** The body's skin weights (4 per vertex, joints index bodySkeleton): the output then has the
   *  fitted garment's, to rig it on the body's skeleton. */
  bodySkin?: SkinWeights;
  /** A rigged body's bind pose (its file's units), for the 'auto' garment skeleton. */
  bodyBindPose?: BindPose;
}

export interface FitMeshesOutput {
  /** The fitted garment in metres, the input's vertex order and triangles. */
  fitted: MeshData;
  /** Converts a garment mesh in metres back to the garment input's own units. */
  toGarmentUnits(m: MeshData): MeshData;
  report: FitReport;
  /** Skin weights of the fitted garment, when the body's were given. */
  skin?: SkinWeights;
  /** Metres per unit of the body as given (1 unless it was converted). */
  bodyScale: number;
}

/** Called as each stage starts and ends (a fit run stage by stage, for progress bars). */
export type { StageListener };

/**
 * Fits `input.garment` onto `input.body`; `log` gets unit notes and core warnings, one line each.
 * With `onStage`, stages run one at a time and the report's timings are their sum.
 */
export function fitMeshes(core: GarmentFitCore, input: FitMeshesInput, log: (line: string) => void, onStage?: StageListener): FitMeshesOutput {
  checkMesh(input.body.mesh, input.body.name);
  checkMesh(input.garment.mesh, input.garment.name);
  for (const u of input.under ?? []) checkMesh(u.mesh, u.name);
  // Product meshes are messy: faces given twice or with no area are left out of the fit.
  const usable = (m: NamedMesh): NamedMesh => {
    const r = withoutUnusableFaces(m.mesh, m.name);
    for (const note of r.notes) log(`note: ${note}`);
    return { mesh: r.mesh, name: m.name };
  };
  const body = usable(input.body), under = (input.under ?? []).map(usable);
  let garment = usable(input.garment);
  // Vertices no face uses stay out of the fit (and of the units' guess), and follow it after.
  const compact = usedVertices(garment.mesh);
  if (compact) {
    const unused = garment.mesh.positions.length / 3 - compact.used.length;
    log(`note: ${garment.name}: ${unused} ${unused > 1 ? 'vertices' : 'vertex'} used by no face moved with the nearest fitted one`);
    garment = { mesh: compact.mesh, name: garment.name };
  }
  // Metres everywhere inside; inputs in other units are converted, with a note.
  const units = normaliseUnits(body.mesh, input.bodySkeleton, garment.mesh, body.name, garment.name);
  for (const note of units.notes) log(`note: ${note}`);
  let { bodySkeleton, garmentSkeleton } = input;
  if (typeof garmentSkeleton === 'object') ({ garment: garmentSkeleton, body: bodySkeleton } = matchSkeletons(garmentSkeleton, bodySkeleton));

  const session = core.createSession();
  try {
    session.setBody(units.body);
    session.setBodySkeleton(bodySkeleton);
    const bind = input.bodyBindPose, s = units.bodyScale;
    if (bind) session.setBodyBindPose(s === 1 ? bind : { positions: bind.positions.map((x) => x * s), heads: bind.heads.map((x) => x * s), tails: bind.tails.map((x) => x * s) });
    session.setGarment(units.garment);
    for (const [name, value] of Object.entries(input.coreOptions ?? {})) session.setOption(name, value);
    for (const u of under) session.addUnderLayer(u.mesh);
    if (input.regions) session.setRegions(input.regions);
    if (input.girths?.length) session.setGirths(input.girths);
    let autoMs = 0;
    if (typeof garmentSkeleton === 'object') session.setGarmentSkeleton(garmentSkeleton.heads, garmentSkeleton.tails);
    else if (garmentSkeleton === 'auto') {
      const t = performance.now();
      session.autoGarmentSkeleton();
      autoMs = performance.now() - t;
    }
    const last: Stage = input.stages === 'align' ? 'align' : 'metrics';
    let timings: Record<string, number> | undefined;
    if (onStage) {
      const run = runStages(session, last, onStage);
      timings = { total: run.total, ...run.stages };
    } else session.run(last);
    // The input's own faces (also those left out of the fit), so outputs keep them.
    const result = session.result();
    const fitted: MeshData = { ...input.garment.mesh, positions: compact ? withUnusedVertices(input.garment.mesh.positions.map((x) => x * units.garmentScale), compact.used, result) : result };
    // The version first, so that a report says which garment-fit made it.
    const report: FitReport = { version, ...session.report() };
    if (timings) report.timings_ms = timings;
    if (autoMs) report.timings_ms.auto_skeleton = autoMs;
    for (const w of report.warnings) log(`warning: ${w}`);
    const t = performance.now();
    const skin = input.bodySkin ? session.skinWeights(input.bodySkin) : undefined;
    if (skin) report.timings_ms.skin_weights = performance.now() - t;
    return { fitted, toGarmentUnits: units.toGarmentUnits, report, bodyScale: units.bodyScale, ...(skin && { skin }) };
  } finally {
    session.dispose();
  }
}

/**
 * The fitted garment as a GLB, with the garment file's primitives, UVs, materials and textures:
 * rigged on `rig` (the body's skin) when the fit has skin weights for it, and then in the body
 * file's units, as its joints are; otherwise static, in the garment file's units and frame.
 */
export function fittedGlb(out: FitMeshesOutput, garment: GarmentDocument, rig?: GltfRig): Promise<Uint8Array> {
  const { fitted, skin, bodyScale } = out;
  if (!rig || !skin) return writeGarmentGlb(garment, out.toGarmentUnits(fitted).positions);
  const inBodyUnits = bodyScale === 1 ? fitted.positions : fitted.positions.map((x) => x / bodyScale);
  return writeGarmentGlb(garment, inBodyUnits, { skin: garmentSkin(rig, skin.joints, skin.weights) });
}
