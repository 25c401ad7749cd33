#!/usr/bin/env bash
# README command 2: set up a fresh Debian 12 machine, build everything with warnings as errors, and run the
# whole test suite through ctest.
#
#   bash scripts/test.sh              Release build in build/ci (what CI runs)
#   bash scripts/test.sh --sanitize   the same suite built with AddressSanitizer and UndefinedBehaviorSanitizer
#                                     (-O1) in build/asan; about twice the build time, and the registration
#                                     trials run ~40 times slower, so it is not part of CI yet
set -euo pipefail
cd "$(dirname "$0")/.."

build=build/ci
options=(-DCMAKE_BUILD_TYPE=Release -DSCANPAINT_WERROR=ON)
timeout=600
if [ "${1:-}" = "--sanitize" ]; then
  build=build/asan
  options+=(-DSCANPAINT_SANITIZE=ON)
  timeout=1800
  export UBSAN_OPTIONS=print_stacktrace=1
elif [ -n "${1:-}" ]; then
  echo "usage: bash scripts/test.sh [--sanitize]" >&2
  exit 2
fi

bash scripts/install-deps.sh
cmake -S . -B "$build" -G Ninja "${options[@]}"
cmake --build "$build" -j"$(nproc)"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" --timeout "$timeout"
