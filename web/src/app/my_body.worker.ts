// The app's "My body" worker: makes the body from measurements off the main thread (the solve
// takes 50-300 ms). The model asset is fetched from the page's own origin; the measurements
// stay in this page.
import { type LoadedBodyModel, makeBodyWith, prepareBodyModel } from '../body_model/make_body';
import { inflateBodyModel } from '../body_model/model';

let model: Promise<LoadedBodyModel> | null = null;

self.onmessage = async (e: MessageEvent<{ id: number; modelUrl: string; measurements: Record<string, number> }>) => {
  const { id, modelUrl, measurements } = e.data;
  try {
    model ??= fetch(modelUrl).then(async (r) => {
      if (!r.ok) throw new Error(`the body model could not be loaded (HTTP ${r.status})`);
      return prepareBodyModel(await inflateBodyModel(new Uint8Array(await r.arrayBuffer())));
    });
    model.catch(() => { model = null; });
    const made = makeBodyWith(await model, measurements);
    // The positions too, so that the page can show the body before it reads the GLB.
    const positions = Float64Array.from(made.mesh.positions), indices = Uint32Array.from(made.mesh.indices);
    (self as unknown as Worker).postMessage({ id, glb: made.glb, positions, indices, report: made.report },
      [made.glb.buffer, positions.buffer, indices.buffer]);
  } catch (err) {
    (self as unknown as Worker).postMessage({ id, error: err instanceof Error ? err.message : String(err) });
  }
};
