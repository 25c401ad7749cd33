#!/usr/bin/env bash
# README command 2: set up a fresh Debian 12 machine, build everything with warnings as errors, and run the
# whole test suite through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake -S . -B build/ci -G Ninja -DCMAKE_BUILD_TYPE=Release -DSCANPAINT_WERROR=ON
cmake --build build/ci -j"$(nproc)"
ctest --test-dir build/ci --output-on-failure -j"$(nproc)" --timeout 600
