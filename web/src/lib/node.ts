// The library in Node: fitGarment() runs each fit in a worker_threads thread; relative paths
// and URLs are taken relative to the working directory; file: URLs and http(s) URLs are read.
import { resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { Worker } from 'node:worker_threads';
import { fitGarmentIn, type FitEnvironment, type FitGarmentOptions, type FitGarmentResult, type MeshSource } from './fit_garment';
import type { FitWorkerMessage } from './protocol';
import { readFile } from 'node:fs/promises';
import { cachedBodyModel, makeBodyFrom, type MakeBodyLibOptions } from './make_body';
import type { MadeBody, MeasurementInput } from './make_body';
import { BODY_MODEL_PATH } from '../body_model/node';
import { recommendSizeIn, type GarmentSize, type RecommendSizeOptions } from './sizes';
import type { SizeTable } from './sizes';

export * from './fit_garment';

const node: FitEnvironment = {
  startWorker() {
    // node_worker.mjs: compiled in the package; from the sources, it loads node_worker.ts through tsx.
    const worker = new Worker(new URL('./node_worker.mjs', import.meta.url));
    let answered = false;
    return {
      post: (request) => worker.postMessage(request),
      listen(onMessage, onCrash) {
        worker.on('message', (m: FitWorkerMessage) => {
          if (m.kind !== 'progress') answered = true;
          onMessage(m);
        });
        worker.on('error', (e) => onCrash(e.message));
        worker.on('exit', (code) => {
          if (!answered) onCrash(`it exited with code ${code}`);
        });
      },
      terminate() {
        answered = true;
        void worker.terminate();
      },
    };
  },
  absoluteUrl(url) {
    if (url instanceof URL) return url.href;
    // A scheme of two letters or more (file:, https:, blob:); a Windows drive letter is a path.
    return /^[a-z][a-z0-9+.-]+:/i.test(url) ? new URL(url).href : pathToFileURL(resolve(url)).href;
  },
};

/** Fits `garment` onto `body` in a worker thread: the fitted mesh and its report. */
export function fitGarment(garment: MeshSource, body: MeshSource, options?: FitGarmentOptions): Promise<FitGarmentResult> {
  return fitGarmentIn(node, garment, body, options);
}

export type { MadeBody, MeasurementInput, MakeBodyLibOptions } from './make_body';
export { MeasurementError } from './make_body';

/** Makes a rigged body from measurements (see the browser's makeBody); `result.glb` is a body for fitGarment. */
export function makeBody(measurements: MeasurementInput | string, options: MakeBodyLibOptions = {}): Promise<MadeBody> {
  const path = options.bodyModelUrl ? (String(options.bodyModelUrl).startsWith('file:') ? fileURLToPath(options.bodyModelUrl) : resolve(String(options.bodyModelUrl))) : BODY_MODEL_PATH;
  return makeBodyFrom(cachedBodyModel(path, async () => new Uint8Array(await readFile(path))), measurements, options);
}

export type { GarmentSize, RecommendSizeOptions, SizeTable, SizeRow, SizeGirthRow } from './sizes';

/**
 * Fits each size onto the body and tells which fits: per size the ease at the bust, waist and
 * hips (garment girth - body girth there), tight / ok / loose, and the recommended size (or null
 * and why). The body: a made body (makeBody) or the bytes of an hm08 body (GLB).
 */
export function recommendSize(sizes: GarmentSize[], body: MadeBody | Uint8Array | ArrayBuffer, options: RecommendSizeOptions & MakeBodyLibOptions = {}): Promise<SizeTable> {
  return recommendSizeIn({ fit: fitGarment, model: () => cachedBodyModel(BODY_MODEL_PATH, async () => new Uint8Array(await readFile(BODY_MODEL_PATH))) }, sizes, body, options);
}
