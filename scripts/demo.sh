#!/usr/bin/env bash
# README command 1: set up a fresh Debian 12 machine, build scanpaint (Release) and run the main job on the
# embedded default, the Stanford bunny of the glmark2-data package.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DSCANPAINT_BUILD_TESTS=OFF -DSCANPAINT_BUILD_BENCH=OFF
cmake --build build/release -j"$(nproc)" --target scanpaint

bunny=/usr/share/glmark2/models/bunny.obj
mkdir -p out
./build/release/src/cli/scanpaint info "$bunny"
./build/release/src/cli/scanpaint convert "$bunny" out/bunny.ply
./build/release/src/cli/scanpaint convert "$bunny" out/bunny.glb
./build/release/src/cli/scanpaint convert "$bunny" out/bunny-x16.ply --subdivide 2
./build/release/src/cli/scanpaint info out/bunny-x16.ply
echo "demo: wrote out/bunny.ply, out/bunny.glb and out/bunny-x16.ply (subdivided twice)"
# With a display the painter opens (close its window to finish); without one, or with
# SCANPAINT_DEMO_HEADLESS=1, the same session runs headless and writes under out/demo.
demo_flags=()
if [ -z "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] || [ "${SCANPAINT_DEMO_HEADLESS:-0}" = 1 ]; then demo_flags+=(--headless); fi
./build/release/src/cli/scanpaint demo -o out/demo "${demo_flags[@]}"
