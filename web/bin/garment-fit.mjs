#!/usr/bin/env node
// The command line from the sources, through tsx (the tests and a clone use it; the package's
// bin is the compiled dist/node/garment-fit.js, built from web/src/cli/bin.ts).
import { register } from 'tsx/esm/api';

register();
const { main } = await import('../src/cli/main.ts');
process.exitCode = await main(process.argv.slice(2));
