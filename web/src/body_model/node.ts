// The body model in Node: the asset read from the repository's public/body_model/ (or a path).
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import { type LoadedBodyModel, type MadeBody, type MakeBodyOptions, type MeasurementInput, makeBodyWith, prepareBodyModel } from './make_body';

export const BODY_MODEL_PATH = fileURLToPath(new URL('../../../public/body_model/hm08_body_model.bin', import.meta.url));

let cached: LoadedBodyModel | undefined;

/** The body model (read once per process). */
export function loadBodyModel(path = BODY_MODEL_PATH): LoadedBodyModel {
  if (path === BODY_MODEL_PATH && cached) return cached;
  const loaded = prepareBodyModel(readFileSync(path));
  if (path === BODY_MODEL_PATH) cached = loaded;
  return loaded;
}

/** makeBody in Node: the rigged body (GLB, mesh, skeleton, report) from measurements. */
export function makeBodySync(measurements: MeasurementInput, options: MakeBodyOptions & { modelPath?: string } = {}): MadeBody {
  return makeBodyWith(loadBodyModel(options.modelPath), measurements, options);
}
