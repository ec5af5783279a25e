#!/usr/bin/env bash
# Configures and builds osdg2. Usage: tools/build.sh [--sanitize]
#   default:     Release build in build/   (executables in build/bin/)
#   --sanitize:  ASan + UBSan build in build-asan/
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install-deps.sh

build_dir=build
options=(-DCMAKE_BUILD_TYPE=Release)
if [ "${1:-}" = "--sanitize" ]; then
  build_dir=build-asan
  options=(-DCMAKE_BUILD_TYPE=RelWithDebInfo -DOSDG2_SANITIZE=ON)
fi
cmake -S . -B "$build_dir" -G Ninja "${options[@]}" >/dev/null
ninja -C "$build_dir"
echo "$build_dir"
