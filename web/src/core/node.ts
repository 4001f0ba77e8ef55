// Loads the core in Node (CLI, tests, batch): the glue cannot fetch a file path under Node 20,
// so the binary is read here and handed over (TOOLCHAIN.md).
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import createGarmentFitCore from './wasm/garment_fit_core.mjs';
import { GarmentFitCore } from './core';

let core: Promise<GarmentFitCore> | undefined;

/** The core with the .wasm built into web/src/core/wasm/, or with the one at `wasm` (a file URL). */
export function loadCoreNode(wasm?: URL): Promise<GarmentFitCore> {
  if (wasm) return loadCoreFrom(wasm);
  core ??= loadCoreFrom(new URL('./wasm/garment_fit_core.wasm', import.meta.url));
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
