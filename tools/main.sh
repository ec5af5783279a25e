#!/usr/bin/env bash
# The main job on its embedded default: builds osdg2, converts the embedded
# default mesh (far::defaultMesh: 20 quads, valences 3, 4 and 5) into the G2
# patch table and prints `info` with the measured continuity: the
# curvature-tensor gap of the biseptic G2 caps beside OpenSubdiv's Gregory end
# caps on the same mesh.
set -euo pipefail
cd "$(dirname "$0")/.."
log=$(mktemp)
trap 'rm -f "$log"' EXIT
bash tools/build.sh >/dev/null 2>"$log" || { cat "$log" >&2; echo "main: the build failed (log above)" >&2; exit 1; }
./build/bin/osdg2 info --default --continuity
