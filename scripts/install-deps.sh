#!/usr/bin/env bash
# Installs every Debian 12 package scanpaint needs to build, test and run. Idempotent: packages
# already present are skipped, so a second run does no work and needs no network.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libembree-dev libtbb-dev
  libtinygltf-dev libstb-dev
  libgdcm-dev zlib1g-dev lib3mf-dev
  nlohmann-json3-dev libcli11-dev
  libopenxr-dev libopenxr-loader1
  libglfw3-dev libepoxy-dev libimgui-dev libegl-dev libgl-dev libosmesa6-dev libegl-mesa0 libgl1-mesa-dri
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  clang-14 libclang-rt-14-dev
  xvfb xauth imagemagick
  python3-open3d
  glmark2-data
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
