#!/usr/bin/env bash
# README command 2 (what CI runs): set up a fresh Debian 12 machine, build everything with warnings as errors,
# and run the whole test suite through ctest.
#
#   bash scripts/test.sh             the whole suite built by clang-14 with AddressSanitizer and
#                                    UndefinedBehaviorSanitizer (build/asan): every test also fails on a memory
#                                    error, a leak or undefined behaviour. This is CI's run.
#   bash scripts/test.sh --release   the same suite in a plain Release build by the system's GCC (build/ci): less build
#                                    time and a quarter of the test time, for day-to-day work.
#
# The sanitized build is -O1 (-O2 for the registration, spatial, volume and paint code and the paint soak's runner), with UBSan's vptr check left out
# (cmake/ScanpaintTargets.cmake says why). A sanitizer report aborts the test that caused it.
set -euo pipefail
cd "$(dirname "$0")/.."

build=build/asan
# Only what the tests run: the benchmarks are not built under the sanitizers (they are measured in Release,
# docs/benchmarks.md, and `bash scripts/test.sh --release` still compiles them).
# clang-14 (a Debian package, installed below): under the sanitizers it compiles this code in 40-60 % of
# GCC 12's time (the Eigen-heavy registration batch 49 s against 123 s), docs/benchmarks.md.
options=(-DCMAKE_BUILD_TYPE=Release -DSCANPAINT_SANITIZE=ON -DSCANPAINT_BUILD_BENCH=OFF
         -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14)
timeout=1800
case "${1:-}" in
  "") ;;
  --release)
    build=build/ci
    options=(-DCMAKE_BUILD_TYPE=Release -DSCANPAINT_SANITIZE=OFF)
    timeout=600
    ;;
  *)
    echo "usage: bash scripts/test.sh [--release]" >&2
    exit 2
    ;;
esac

bash scripts/install-deps.sh
# print_stacktrace names the line of a UBSan report; -fno-sanitize-recover makes every report fatal.
export UBSAN_OPTIONS=print_stacktrace=1
# A tree configured earlier with another compiler (GCC, before the sanitized build moved to clang) starts
# afresh: CMake would otherwise reset its cache on the compiler change and drop the options above.
if [ -f "$build/CMakeCache.txt" ] && [ "$build" = build/asan ] &&
   ! grep -q '^CMAKE_CXX_COMPILER:[A-Z]*=.*clang++-14$' "$build/CMakeCache.txt"; then
  echo "test.sh: $build was configured with another compiler; configuring it afresh with clang-14" >&2
  rm -rf "$build/CMakeCache.txt" "$build/CMakeFiles"
fi
cmake -S . -B "$build" -G Ninja -DSCANPAINT_WERROR=ON "${options[@]}"
cmake --build "$build" -j"$(nproc)"
ctest --test-dir "$build" --output-on-failure -j"$(nproc)" --timeout "$timeout"
