#!/usr/bin/env bash
# The whole test suite: the structure checks of web/src (layers, lengths) and of the core (sizes,
# include layers, the C++/TypeScript contract), native unit tests (ctest), the WASM build, then
# Vitest in Node (unit + WASM core), the browser end-to-end tests in headless Chromium, and the
# packed package.
set -euo pipefail
cd "$(dirname "$0")/.."
npm run check:web    # import layers and function/file lengths of web/src (seconds)
npm run check:core   # the core's sizes, include layers and C++/TypeScript contract (fast)
bash scripts/test-native.sh
bash scripts/build-wasm.sh
npx tsc --noEmit -p tsconfig.json
npx vitest run --config tests/vitest.config.ts
if [ -d tests/e2e ] && ls tests/e2e/*.test.ts >/dev/null 2>&1; then
  npx vite build --config web/vite.config.ts
  bash scripts/build-lib.sh
  node scripts/sizes.mjs   # the shop page's size budgets (issue 5)
  npx vitest run --config tests/e2e/vitest.config.ts
fi
# The package as users install it: npm pack (prepack rebuilds dist/lib and dist/node), the
# tarball installed in a temporary folder, every documented use from there (issue 16).
npx vitest run --config tests/package/vitest.config.ts
