// Loads the core in Node (CLI, tests, batch): the glue cannot fetch a file path under Node 20,
// so the binary is read here and handed over (docs/toolchain.md).
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import createGarmentFitCore from './wasm/garment_fit_core.mjs';
import { GarmentFitCore } from './core';

// The package's Node build (web/vite.node.config.ts) defines where its one .wasm is, relative
// to the compiled files (the browser library's, dist/lib/); from the sources it is the build's.
declare const __GARMENT_FIT_NODE_WASM__: string | undefined;
const DEFAULT_WASM = typeof __GARMENT_FIT_NODE_WASM__ === 'string' ? __GARMENT_FIT_NODE_WASM__ : './wasm/garment_fit_core.wasm';

let core: Promise<GarmentFitCore> | undefined;

/** The core with the package's .wasm (from the sources: web/src/core/wasm/), or with the one at `wasm` (a file URL). */
export function loadCoreNode(wasm?: URL): Promise<GarmentFitCore> {
  if (wasm) return loadCoreFrom(wasm);
  core ??= loadCoreFrom(new URL(DEFAULT_WASM, import.meta.url));
  return core;
}

async function loadCoreFrom(url: URL): Promise<GarmentFitCore> {
  let wasmBinary: Uint8Array;
  try {
    wasmBinary = readFileSync(fileURLToPath(url));
  } catch {
    throw new Error(`the WASM core is not built (${fileURLToPath(url)} is missing): run npm run build:wasm`);
  }
  return new GarmentFitCore(await createGarmentFitCore({ wasmBinary }));
}
