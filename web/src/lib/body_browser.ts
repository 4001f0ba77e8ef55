// The library's makeBody and recommendSize in a browser (the element loads this module only
// when it is given measurements).
import { fitGarment } from './browser_fit';
import { cachedBodyModel, makeBodyFrom, type MakeBodyLibOptions } from './make_body';
import type { MadeBody, MeasurementInput } from './make_body';
import { recommendSizeIn, type GarmentSize, type RecommendSizeOptions } from './sizes';
import type { SizeTable } from './sizes';

export type { MadeBody, MeasurementInput, MakeBodyLibOptions } from './make_body';
export { MeasurementError } from './make_body';

/**
 * Makes a rigged body from measurements ({"gender": 0, "height_cm": 168, "bust_cm": 92, ...}),
 * in the page: the model asset is fetched from the page's own origin, the measurements never leave.
 */
export function makeBody(measurements: MeasurementInput | string, options: MakeBodyLibOptions = {}): Promise<MadeBody> {
  return makeBodyFrom(pageBodyModel(options), measurements, options);
}

// The model asset from the page's own origin (or `bodyModelUrl`), fetched once.
function pageBodyModel(options: MakeBodyLibOptions) {
  const url = new URL(options.bodyModelUrl ?? '/body_model/hm08_body_model.bin.gz', globalThis.document?.baseURI ?? globalThis.location.href).href;
  return cachedBodyModel(url, async () => {
    const res = await fetch(url);
    if (!res.ok) throw new Error(`body model: ${url}: HTTP ${res.status}`);
    return new Uint8Array(await res.arrayBuffer());
  });
}

export type { GarmentSize, RecommendSizeOptions, SizeTable, SizeRow, SizeGirthRow } from './sizes';

/**
 * Fits each size onto the body and tells which fits: per size the ease at the bust, waist and
 * hips (garment girth - body girth there), tight / ok / loose, and the recommended size (or null
 * and why). The body: a made body (makeBody) or the bytes of an hm08 body (GLB).
 */
export function recommendSize(sizes: GarmentSize[], body: MadeBody | Uint8Array | ArrayBuffer, options: RecommendSizeOptions & MakeBodyLibOptions = {}): Promise<SizeTable> {
  return recommendSizeIn({ fit: fitGarment, model: () => pageBodyModel(options) }, sizes, body, options);
}
