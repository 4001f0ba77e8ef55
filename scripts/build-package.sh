#!/usr/bin/env bash
# What `npm pack` / `npm publish` run first (package.json "prepack"): the WASM core and the
# library build (scripts/build-lib.sh), i.e. everything package.json's "files" ships.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build-wasm.sh
bash scripts/build-lib.sh
