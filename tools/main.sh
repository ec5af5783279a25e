#!/usr/bin/env bash
# The main job on its embedded default: builds osdg2 and prints the stencil
# diagnostics of the default valence (5) with the default variant (fair-limit).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh >/dev/null
./build/bin/osdg2 stencil --valence 5 --format text --diagnostics
