// The worker_threads thread behind fitGarment() in Node: one request, one answer.
import { readFile } from 'node:fs/promises';
import { fileURLToPath } from 'node:url';
import { parentPort } from 'node:worker_threads';
import { loadCoreNode } from '../core/node';
import { InputError } from '../io/types';
import { fetchBytes, hostFitRequest } from './fit_host';
import type { FitWorkerRequest } from './protocol';

async function readBytes(url: string): Promise<Uint8Array> {
  if (!url.startsWith('file:')) return fetchBytes(url);
  const path = fileURLToPath(url);
  let bytes: Uint8Array;
  try {
    bytes = await readFile(path);
  } catch {
    throw new InputError(`could not read ${path} (it does not exist or is not readable)`);
  }
  if (bytes.length === 0) throw new InputError(`${path} is empty`);
  return bytes;
}

const port = parentPort!;
port.once('message', (req: FitWorkerRequest) =>
  void hostFitRequest(req, { loadCore: (url) => loadCoreNode(url === undefined ? undefined : new URL(url)), readBytes }, (m, transfer) => port.postMessage(m, transfer)));
