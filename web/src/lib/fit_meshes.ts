// One fit of parsed inputs through a FitSession: checks, units, skeletons, side inputs, the run.
// Shared by the CLI (files in, files out) and the library's workers (bytes or URLs in, typed
// arrays out), so that both fit the same way.
import type { EmbeddedSkeleton, FitReport, GarmentFitCore, GirthTarget, SkinWeights, Stage } from '../core/core';
import type { GltfRig } from '../io/gltf';
import { writeGarmentGlb, type GarmentDocument } from '../io/garment_document';
import { garmentSkin } from '../io/garment_rig';
import { checkMesh, usedVertices, withUnusedVertices, withoutUnusableFaces } from '../io/mesh_check';
import { checkSkeletonFitsBody, matchSkeletons } from '../io/skeleton';
import { InputError, type MeshData, type SkeletonData } from '../io/types';
import { bodyInMetres, garmentInMetres, positionsInUnits, scaledPositions, UNIT_WORD, type BodyFromFile, type LengthUnit } from '../io/units';
import { version } from '../version';
import { runStages, type StageListener } from '../core/run_stages';

/** A mesh with the name used in messages ("garment dress.obj"). */
export interface NamedMesh {
  mesh: MeshData;
  name: string;
}

export interface FitMeshesInput {
  /** The body as its file gives it: mesh, and a glTF skin's skeleton and bind pose (the file's units). */
  body: NamedMesh & BodyFromFile;
  /** A skeleton JSON's skeleton (metres), in place of the body file's own (and its bind pose). */
  bodySkeleton?: SkeletonData;
  garment: NamedMesh;
  /** The garment skeleton S_G: given, 'auto' (placed from the body's, §4.1) or 'body' (a copy of S_H). */
  garmentSkeleton: SkeletonData | 'auto' | 'body';
  /** Per-body-vertex loading coefficients (§5.1); absent: the defaults from the skeleton. */
  regions?: Float64Array | null;
  girths?: GirthTarget[];
  /** Already fitted garments that become part of the body (§6). */
  under?: NamedMesh[];
  /** 'align' stops after global alignment; 'skeleton' after the garment skeleton (nothing fitted). */
  stages?: 'align' | 'all' | 'skeleton';
  /** Core options by name (e.g. voxel_size_m), over ONE_FIT_CORE_OPTIONS. */
  coreOptions?: Record<string, number>;
  /** The body's skin weights (4 per vertex, joints index bodySkeleton): the output then has the
   *  fitted garment's, to rig it on the body's skeleton. */
  bodySkin?: SkinWeights;
}

export interface FitMeshesOutput {
  /** The fitted garment in metres, the input's vertex order and triangles. */
  fitted: MeshData;
  report: FitReport;
  /** Skin weights of the fitted garment, when the body's were given. */
  skin?: SkinWeights;
  /** Metres per unit of the body as given (1 unless it was converted), and that unit. */
  bodyScale: number;
  bodyUnits: LengthUnit;
  /** Metres per unit of the garment as given. */
  garmentScale: number;
  /** The garment skeleton the fit used, in metres (with per joint confidence when automatic). */
  garmentSkeleton: EmbeddedSkeleton;
}

/** The fitted garment's positions in the body file's units: what an OBJ output holds (it goes with that body). */
export function fittedInBodyUnits(out: FitMeshesOutput): Float64Array {
  return positionsInUnits(out.fitted.positions, out.bodyScale);
}

/** One line for the user when the output is not in the garment file's own units, else undefined. */
export function outputUnitsNote(out: FitMeshesOutput, file: string): string | undefined {
  if (out.garmentScale === out.bodyScale) return undefined;
  return `note: ${file} is written in ${UNIT_WORD[out.bodyUnits]}, the units of the body it was fitted onto`;
}

/** Called as each stage starts and ends (a fit run stage by stage, for progress bars). */
export type { StageListener };

/**
 * Fits `input.garment` onto `input.body`; `log` gets unit notes and core warnings, one line each.
 * With `onStage`, stages run one at a time and the report's timings are their sum.
 */
/**
 * The core options of a fit that no edit follows (library, CLI, batch, shop element): the
 * cloth's edges are also taken out of the body (wasm-core/src/edge_contact.h). The app, which
 * re-fits on every edit, keeps the core's default (off): it makes edits 2-14x slower.
 */
export const ONE_FIT_CORE_OPTIONS: Readonly<Record<string, number>> = { resolve_edge_contacts: 1 };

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
  // Metres everywhere inside; inputs in other units are converted, with a note (io/units.ts).
  const fromFile = bodyInMetres({ mesh: body.mesh, skeleton: input.body.skeleton, bindPose: input.body.bindPose }, body.name);
  const garmentUnits = garmentInMetres(garment.mesh, garment.name, fromFile.mesh);
  // The skin's bind pose belongs to its own joints, not to a skeleton given beside it.
  const bind = input.bodySkeleton ? undefined : fromFile.bindPose;
  let bodySkeleton = input.bodySkeleton ?? fromFile.skeleton;
  if (!bodySkeleton) throw new InputError(`${body.name} has no skeleton: give a skeleton JSON or a rigged glTF body`);
  checkSkeletonFitsBody(bodySkeleton, fromFile.mesh.positions, body.name);
  for (const u of [fromFile.units, garmentUnits]) if (u.scale !== 1) log(`note: ${u.note}`);
  let { garmentSkeleton } = input;
  if (typeof garmentSkeleton === 'object') ({ garment: garmentSkeleton, body: bodySkeleton } = matchSkeletons(garmentSkeleton, bodySkeleton));

  const session = core.createSession();
  try {
    session.setBody(fromFile.mesh);
    session.setBodySkeleton(bodySkeleton);
    if (bind) session.setBodyBindPose(bind);
    session.setGarment(garmentUnits.mesh);
    for (const [name, value] of Object.entries({ ...ONE_FIT_CORE_OPTIONS, ...input.coreOptions })) session.setOption(name, value);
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
    const last: Stage | null = input.stages === 'skeleton' ? null : input.stages === 'align' ? 'align' : 'metrics';
    let timings: Record<string, number> | undefined;
    if (!last) { /* the garment skeleton alone */ } else if (onStage) {
      const run = runStages(session, last, onStage);
      timings = { total: run.total, ...run.stages };
    } else session.run(last);
    // The input's own faces (also those left out of the fit), so outputs keep them.
    const result = last ? session.result() : garmentUnits.mesh.positions;
    const fitted: MeshData = { ...input.garment.mesh, positions: compact ? withUnusedVertices(scaledPositions(input.garment.mesh.positions, garmentUnits.scale), compact.used, result) : result };
    // The version first, so that a report says which garment-fit made it.
    const report: FitReport = { version, ...session.report() };
    if (timings) report.timings_ms = timings;
    if (autoMs) report.timings_ms.auto_skeleton = autoMs;
    for (const w of report.warnings) log(`warning: ${w}`);
    const t = performance.now();
    const skin = input.bodySkin ? session.skinWeights(input.bodySkin) : undefined;
    if (skin) report.timings_ms.skin_weights = performance.now() - t;
    return {
      fitted, report, bodyScale: fromFile.units.scale, bodyUnits: fromFile.units.units, garmentScale: garmentUnits.scale,
      garmentSkeleton: session.garmentSkeleton(), ...(skin && { skin }),
    };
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
  const { fitted, skin } = out;
  if (!rig || !skin) return writeGarmentGlb(garment, positionsInUnits(fitted.positions, out.garmentScale));
  return writeGarmentGlb(garment, fittedInBodyUnits(out), { skin: garmentSkin(rig, skin.joints, skin.weights) });
}
