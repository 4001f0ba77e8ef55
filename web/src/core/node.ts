// Loads the core in Node (CLI, tests, batch): the glue cannot fetch a file path under Node 20,
// so the binary is read here and handed over (TOOLCHAIN.md).
import { readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import createGarmentFitCore from './wasm/garment_fit_core.mjs';
import { GarmentFitCore } from './core';

let core: Promise<GarmentFitCore> | undefined;

export function loadCoreNode(): Promise<GarmentFitCore> {
  core ??= (async () => {
    const url = new URL('./wasm/garment_fit_core.wasm', import.meta.url);
    let wasmBinary: Uint8Array;
    try {
      wasmBinary = readFileSync(fileURLToPath(url));
    } catch {
      throw new Error(`the WASM core is not built (${fileURLToPath(url)} is missing): run npm run build:wasm`);
    }
    return new GarmentFitCore(await createGarmentFitCore({ wasmBinary }));
  })();
  return core;
}
