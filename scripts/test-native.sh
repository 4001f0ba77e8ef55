#!/usr/bin/env bash
# Builds the core natively and runs its GoogleTest unit tests with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -f build/native/build.ninja ]; then
  cmake -S . -B build/native -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
cmake --build build/native
ctest --test-dir build/native --output-on-failure "$@"
