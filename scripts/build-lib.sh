#!/usr/bin/env bash
# The library build (after the app's vite build, which empties dist/), what the package ships:
# - dist/lib/: the browser ES modules garment-fit.js and garment-fit-view.js with their worker
#   and garment_fit_core.wasm, and the TypeScript declarations in dist/lib/types/ (emitted by
#   tsc from the sources, their relative imports given .js extensions for "node16" resolution);
# - dist/node/: the CLI (the package's bin) and the Node entry, compiled for plain Node.
set -euo pipefail
cd "$(dirname "$0")/.."
npx vite build --config web/vite.lib.config.ts --logLevel warn
# The body model (makeBody) ships beside the library: the Node build reads it from there.
cp public/body_model/hm08_body_model.bin.gz dist/lib/
npx vite build --config web/vite.node.config.ts
chmod +x dist/node/garment-fit.js
rm -rf dist/lib/types
npx tsc -p tsconfig.lib.json
# The wrapper's declarations import the module's hand-written types (web/src/core/wasm/ is not committed).
mkdir -p dist/lib/types/core/wasm
cp web/src/core/garment_fit_core.d.mts dist/lib/types/core/wasm/garment_fit_core.d.mts
node scripts/dts-extensions.mjs dist/lib/types
