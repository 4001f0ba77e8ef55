// A batch worker thread: fits the pairs it is sent, one at a time, with its own WASM core.
// Compiled to dist/node/batch_worker.mjs; batch_worker.mjs beside this file runs it from the sources.
import { parentPort } from 'node:worker_threads';
import { runFitJob, type FitJob } from './fit_job';

const port = parentPort!;
port.on('message', async ({ index, job }: { index: number; job: FitJob }) => {
  const t0 = performance.now();
  try {
    const report = await runFitJob(job, () => {});
    port.postMessage({ index, ok: true, ms: performance.now() - t0, report });
  } catch (e) {
    port.postMessage({ index, ok: false, ms: performance.now() - t0, error: e instanceof Error ? e.message : String(e) });
  }
});
