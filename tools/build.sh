#!/usr/bin/env bash
# Configures and builds osdg2. Usage: tools/build.sh [--sanitize | --thread]
#   default:     Release build in build/   (executables in build/bin/)
#   --sanitize:  ASan + UBSan build in build-asan/
#   --thread:    ThreadSanitizer build in build-tsan/: the CPU libraries and
#                thread_safety_test only (no Vulkan, viewer, CLI or install)
#   Prints the build folder as its only line on stdout; the set-up and build
#   logs go to stderr, so a caller that reads the folder still shows a failure.
set -euo pipefail
exec 3>&1 1>&2
cd "$(dirname "$0")/.."
bash tools/install-deps.sh

build_dir=build
options=(-DCMAKE_BUILD_TYPE=Release)
targets=()
case "${1:-}" in
  --sanitize)
    build_dir=build-asan
    options=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DOSDG2_SANITIZE=ON) ;;
  --thread)
    build_dir=build-tsan
    options=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DOSDG2_SANITIZE=thread -DOSDG2_VULKAN=OFF -DOSDG2_BUILD_VIEWER=OFF
             -DOSDG2_INSTALL=OFF)
    targets=(thread_safety_test) ;;
esac
cmake -S . -B "$build_dir" -G Ninja "${options[@]}" >/dev/null
ninja -C "$build_dir" "${targets[@]}"
echo "$build_dir" >&3
