// makeBody(measurements): the shopper's rigged body made on the device from a few numbers
// (web/src/body_model). Its `glb` is what fitGarment takes as `body`; nothing leaves the page.
import { inflateBodyModel } from '../body_model/model';
import { type LoadedBodyModel, type MadeBody, type MakeBodyOptions, type MeasurementInput, makeBodyWith, prepareBodyModel } from '../body_model/make_body';

export type { MadeBody, MakeBodyOptions, MeasurementInput } from '../body_model/make_body';
export { MeasurementError } from '../body_model/make_body';

export interface MakeBodyLibOptions extends MakeBodyOptions {
  /** where the body model asset is (default: /body_model/hm08_body_model.bin.gz on the page's origin, in Node the package's copy). */
  bodyModelUrl?: string | URL;
}

const loaded = new Map<string, Promise<LoadedBodyModel>>();

/** The model behind `key`, read once (per page or process). */
export function cachedBodyModel(key: string, read: () => Promise<Uint8Array>): Promise<LoadedBodyModel> {
  let p = loaded.get(key);
  if (!p) {
    p = read().then(inflateBodyModel).then(prepareBodyModel);
    p.catch(() => loaded.delete(key));
    loaded.set(key, p);
  }
  return p;
}

export async function makeBodyFrom(model: Promise<LoadedBodyModel>, measurements: MeasurementInput | string, options: MakeBodyOptions = {}): Promise<MadeBody> {
  const m = typeof measurements === 'string' ? JSON.parse(measurements) as MeasurementInput : measurements;
  return makeBodyWith(await model, m, options);
}
