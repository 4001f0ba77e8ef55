// The library in a browser: fitGarment() runs each fit in a module Web Worker; relative URLs
// are taken relative to the page.
import { fitGarmentIn, type FitEnvironment, type FitGarmentOptions, type FitGarmentResult, type MeshSource } from './fit_garment';
import type { FitWorkerMessage } from './protocol';

export * from './fit_garment';

const browser: FitEnvironment = {
  startWorker() {
    const worker = new Worker(new URL('./fit_garment.worker.ts', import.meta.url), { type: 'module' });
    return {
      post: (request) => worker.postMessage(request),
      listen(onMessage, onCrash) {
        worker.onmessage = (e: MessageEvent<FitWorkerMessage>) => onMessage(e.data);
        worker.onerror = (e) => {
          e.preventDefault();
          onCrash(e.message || 'it could not start');
        };
      },
      terminate: () => worker.terminate(),
    };
  },
  absoluteUrl: (url) => new URL(url, globalThis.document?.baseURI ?? globalThis.location.href).href,
};

/** Fits `garment` onto `body` in a Web Worker: the fitted mesh and its report. */
export function fitGarment(garment: MeshSource, body: MeshSource, options?: FitGarmentOptions): Promise<FitGarmentResult> {
  return fitGarmentIn(browser, garment, body, options);
}
