#!/usr/bin/env bash
# Builds the WASM core into web/src/core/wasm/ (emcmake + ninja; see docs/toolchain.md).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v emcmake >/dev/null || { echo "emscripten is missing: run npm run setup (or apt-get install emscripten)" >&2; exit 1; }
export NODE_PATH=/usr/share/nodejs   # the -O3 ES6 link needs acorn from here
if [ ! -f build/wasm/build.ninja ]; then
  emcmake cmake -S . -B build/wasm -G Ninja -DEigen3_DIR=/usr/share/eigen3/cmake \
    -DCMAKE_CROSSCOMPILING_EMULATOR=/usr/bin/node >/dev/null
fi
cmake --build build/wasm
cp web/src/core/garment_fit_core.d.mts web/src/core/wasm/garment_fit_core.d.mts
