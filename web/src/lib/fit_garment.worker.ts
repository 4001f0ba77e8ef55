// The Web Worker behind fitGarment() in a browser: one request, one answer.
import { loadCoreBrowser } from '../core/browser';
import { fetchBytes, hostFitRequest } from './fit_host';
import type { FitWorkerRequest } from './protocol';

const scope = self as unknown as DedicatedWorkerGlobalScope;
scope.onmessage = (e: MessageEvent<FitWorkerRequest>) =>
  void hostFitRequest(e.data, { loadCore: (url) => loadCoreBrowser(url), readBytes: fetchBytes }, (m, transfer) => scope.postMessage(m, transfer));
