// Starts the Node fit worker from its TypeScript source through tsx (worker threads do not
// inherit the parent's loaders), when the library runs from the sources (the tests). The
// package runs the compiled node_worker.mjs instead (web/vite.node.config.ts).
import { register } from 'tsx/esm/api';

register();
await import('./node_worker.ts');
