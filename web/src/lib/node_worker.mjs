// Starts the Node fit worker from its TypeScript source through tsx (worker threads do not
// inherit the parent's loaders), as web/bin/garment-fit.mjs does for the CLI.
import { register } from 'tsx/esm/api';

register();
await import('./node_worker.ts');
