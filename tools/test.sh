#!/usr/bin/env bash
# Builds osdg2 and runs every test with CTest. Usage: tools/test.sh [--sanitize]
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=$(bash tools/build.sh "$@" | tail -n 1)
cd "$build_dir"
ctest --output-on-failure -j 2
