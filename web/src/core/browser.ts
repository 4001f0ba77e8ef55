// Loads the core in a browser page or worker; the .wasm URL is configurable (library users
// host it where they like), by default the one Vite emits.
import createGarmentFitCore from './wasm/garment_fit_core.mjs';
import defaultWasmUrl from './wasm/garment_fit_core.wasm?url';
import { GarmentFitCore } from './core';

export async function loadCoreBrowser(wasmUrl: string = defaultWasmUrl): Promise<GarmentFitCore> {
  const m = await createGarmentFitCore({ locateFile: (p) => (p.endsWith('.wasm') ? wasmUrl : p) });
  return new GarmentFitCore(m);
}
