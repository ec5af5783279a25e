#!/usr/bin/env bash
# Builds osdg2 and runs its tests with CTest. Usage: tools/test.sh [--sanitize | --thread]
#   (none):      every test, Release build (build/)
#   --sanitize:  every test, ASan + UBSan build (build-asan/)
#   --thread:    the tests labelled tsan, ThreadSanitizer build (build-tsan/)
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=$(bash tools/build.sh "$@")
cd "$build_dir"
labels=()
[ "${1:-}" = "--thread" ] && labels=(-L tsan)
ctest --output-on-failure -j 2 "${labels[@]}"
