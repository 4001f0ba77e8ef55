#!/usr/bin/env bash
# npm run bench: stage timings natively and in WASM under Node (median of several runs).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -f build/native/build.ninja ]; then cmake -S . -B build/native -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null; fi
cmake --build build/native --target bench_native >/dev/null
./build/native/bench_native
echo
bash scripts/build-wasm.sh >/dev/null
npx tsx tests/bench/bench.ts "$@"
