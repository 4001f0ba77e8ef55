// The body model in Node: the asset read from the repository's public/body_model/, the
// package's copy beside the library (dist/lib/), or a path.
import { readFileSync } from 'node:fs';
import { gunzipSync } from 'node:zlib';
import { fileURLToPath } from 'node:url';
import { type LoadedBodyModel, type MadeBody, type MakeBodyOptions, type MeasurementInput, makeBodyWith, prepareBodyModel } from './make_body';

// The package's Node build (web/vite.node.config.ts) defines where its copy is.
declare const __GARMENT_FIT_NODE_BODY_MODEL__: string | undefined;
export const BODY_MODEL_PATH = fileURLToPath(new URL(typeof __GARMENT_FIT_NODE_BODY_MODEL__ === 'string'
  ? __GARMENT_FIT_NODE_BODY_MODEL__ : '../../../public/body_model/hm08_body_model.bin.gz', import.meta.url));

let cached: LoadedBodyModel | undefined;

/** The body model (read once per process). */
export function loadBodyModel(path = BODY_MODEL_PATH): LoadedBodyModel {
  if (path === BODY_MODEL_PATH && cached) return cached;
  const stored = readFileSync(path);
  const loaded = prepareBodyModel(stored[0] === 0x1f && stored[1] === 0x8b ? gunzipSync(stored) : stored);
  if (path === BODY_MODEL_PATH) cached = loaded;
  return loaded;
}

/** makeBody in Node: the rigged body (GLB, mesh, skeleton, report) from measurements. */
export function makeBodySync(measurements: MeasurementInput, options: MakeBodyOptions & { modelPath?: string } = {}): MadeBody {
  return makeBodyWith(loadBodyModel(options.modelPath), measurements, options);
}
