// Starts a batch worker thread from its TypeScript source through tsx (worker threads do not
// inherit the parent's loaders), as web/bin/garment-fit.mjs runs the CLI from the sources. The
// package runs the compiled batch_worker.mjs instead (web/vite.node.config.ts).
import { register } from 'tsx/esm/api';

register();
await import('./batch_worker.ts');
