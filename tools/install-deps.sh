#!/usr/bin/env bash
# Installs the Debian 12 packages osdg2 needs (idempotent). Run as root on a
# fresh machine; a no-op when everything is present.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libosd-dev libgtest-dev
  # threaded CPU evaluators: oneTBB (OpenMP is GCC's libgomp, with build-essential)
  libtbb-dev
  # osdg2-viewer (viewer/) and its tests
  libglfw3-dev libxrandr-dev libglm-dev libstb-dev libimgui-dev libvulkan-dev
  mesa-vulkan-drivers glslang-tools xvfb xauth
  # Vulkan validation for the viewer's and the compute back end's tests
  vulkan-validationlayers
  # glTF output of `osdg2 tessellate`
  libtinygltf-dev libmeshoptimizer-dev
  # the libFuzzer targets (tools/fuzz.sh; clang builds the OpenMP evaluator with libomp)
  clang libclang-rt-14-dev libomp-14-dev
)

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

if [ "$(id -u)" -ne 0 ]; then
  echo "osdg2: missing Debian packages: ${missing[*]}; run tools/install-deps.sh as root (or apt-get install them)" >&2
  exit 1
fi
echo "osdg2: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
if ! { apt-get update -qq && apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; }; then
  echo "osdg2: apt-get could not install: ${missing[*]}" >&2
  exit 1
fi
