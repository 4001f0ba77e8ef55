#!/usr/bin/env bash
# The library build, dist/lib/ (after the app's vite build, which empties dist/): the ES modules
# garment-fit.js and garment-fit-view.js with their worker and garment_fit_core.wasm, and the
# TypeScript declarations in dist/lib/types/ (emitted by tsc from the sources).
set -euo pipefail
cd "$(dirname "$0")/.."
npx vite build --config web/vite.lib.config.ts --logLevel warn
npx tsc -p tsconfig.lib.json
# The wrapper's declarations import the module's hand-written types (web/src/core/wasm/ is not committed).
mkdir -p dist/lib/types/core/wasm
cp web/src/core/garment_fit_core.d.mts dist/lib/types/core/wasm/garment_fit_core.d.mts
