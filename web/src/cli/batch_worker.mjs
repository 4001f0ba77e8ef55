// A batch worker thread: fits the pairs it is sent, one at a time, with its own WASM core.
// Plain JavaScript that loads the TypeScript through tsx, as the package's bin does.
import { parentPort } from 'node:worker_threads';
import { register } from 'tsx/esm/api';

register();
const { runFitJob } = await import('./fit_job.ts');

parentPort.on('message', async ({ index, job }) => {
  const t0 = performance.now();
  try {
    const report = await runFitJob(job, () => {});
    parentPort.postMessage({ index, ok: true, ms: performance.now() - t0, report });
  } catch (e) {
    parentPort.postMessage({ index, ok: false, ms: performance.now() - t0, error: e instanceof Error ? e.message : String(e) });
  }
});
