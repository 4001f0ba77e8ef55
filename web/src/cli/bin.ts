#!/usr/bin/env node
// The package's `garment-fit` command, compiled to dist/node/garment-fit.js (web/vite.node.config.ts);
// web/bin/garment-fit.mjs runs the same main() from the sources.
import { main } from './main';

process.exitCode = await main(process.argv.slice(2));
