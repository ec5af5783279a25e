#!/usr/bin/env bash
# The package tests (CTest label `package`, tests/CMakeLists.txt): osdg2 as
# another project uses it. Usage: package_test.sh MODE key=value...
#   install      `cmake --install` of this build tree into a temporary prefix:
#                the files, find_package(osdg2) with its targets and version,
#                examples/limit_points built against it with CMake and with
#                pkg-config, its output against the installed `osdg2 eval`.
#   subproject   examples/limit_points with osdg2 as add_subdirectory(): with
#                Vulkan (configure, shaders) and CPU-only (configure log without
#                glslang, Vulkan, GLFW, ImGui; builds the example and the CLI;
#                output against that CLI's `eval`).
#   cpu-only     top-level CPU-only configure: the log never looks for glslang,
#                Vulkan, GLFW or ImGui; a default configure does (the control).
#   plugin       this build's static libraries linked whole into a shared
#                object, loaded with dlopen; a non-PIC object fails to link
#                into one (the control).
# Exit 77 (CTest: skipped) with the reason where a mode does not apply.
set -euo pipefail

mode=$1
shift
for argument in "$@"; do
  declare "arg_${argument%%=*}=${argument#*=}"
done

work=$(mktemp -d "${TMPDIR:-/tmp}/osdg2-package.XXXXXX")
trap 'rm -rf "$work"' EXIT

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

skip() {
  echo "SKIP: $*"
  exit 77
}

# Runs a command quietly into LOG; on failure shows the log's tail and fails.
run_logged() {
  local log=$1
  shift
  if ! "$@" >"$log" 2>&1; then
    tail -n 40 "$log" >&2
    fail "$* (log: $log)"
  fi
}

# Points on every ptex face of a six-quad cage: corners and points near them
# (on the biseptic caps of valence-3 corners), edges and centres. Dyadic, so
# that Osd::PatchCoord's float (s, t) equal `osdg2 eval`'s double (u, v).
write_points() {
  local face
  for face in 0 1 2 3 4 5; do
    printf '%d 0 0\n%d 0.0625 0.125\n%d 0.5 0.5\n%d 0.9375 0.1875\n%d 1 1\n%d 0.25 0.75\n' \
      "$face" "$face" "$face" "$face" "$face" "$face"
  done
}

# Largest |difference| between limit_points' `px py pz nx ny nz` lines and
# `osdg2 eval`'s columns 1-3 and 19-21 (relative to max(1, |value|)); fails
# when the line counts differ or there are no lines.
max_difference() {
  awk 'NR == FNR { eval[FNR] = $0; n = FNR; next }
       { split(eval[FNR], e, " "); m = FNR
         split("1 2 3 19 20 21", column, " ")
         for (k = 1; k <= 6; ++k) {
           d = $k - e[column[k]]; if (d < 0) d = -d
           s = e[column[k]]; if (s < 0) s = -s; if (s < 1) s = 1
           if (d / s > worst) worst = d / s
         } }
       END { if (m != n || n == 0) { print "lines " m " vs " n; exit 1 } printf "%.3g\n", worst + 0 }' "$2" "$1"
}

# Checks that FIRST (limit_points output) matches EVAL (osdg2 eval output) to 1e-12.
expect_same_surface() {
  local what=$1 first=$2 eval=$3 difference
  difference=$(max_difference "$first" "$eval") || fail "$what: $difference"
  awk -v d="$difference" 'BEGIN { exit !(d <= 1e-12) }' || fail "$what: differs from osdg2 eval by $difference"
  echo "$what: $(wc -l <"$first") points, max difference from osdg2 eval $difference"
}

configure_log_mentions() {
  grep -i -q -E "$2" "$1"
}

# --- install ---------------------------------------------------------------
mode_install() {
  local prefix=$work/prefix libdir=$arg_libdir
  run_logged "$work/install.log" cmake --install "$arg_build" --prefix "$prefix"
  echo "installed into the prefix:"
  (cd "$prefix" && find . \( -type f -o -type l \) | sed 's|^\./|  |' | sort)

  local archive=a
  [ "$arg_shared" = 1 ] && archive=so
  local expected=(
    include/osdg2/stencil/cap_stencil.h include/osdg2/far/patch_table.h include/osdg2/far/mesh.h
    include/osdg2/osd/cpu_evaluator.h
    "$libdir/libosdg2_stencil.$archive" "$libdir/libosdg2_far.$archive"
    bin/osdg2
    "$libdir/cmake/osdg2/osdg2Config.cmake" "$libdir/cmake/osdg2/osdg2ConfigVersion.cmake"
    "$libdir/cmake/osdg2/osdg2Targets.cmake" "$libdir/cmake/osdg2/FindOpenSubdiv.cmake"
    "$libdir/pkgconfig/osdg2.pc")
  if [ "$arg_vulkan" = 1 ]; then
    expected+=(include/osdg2/vk/evaluator.h "$libdir/libosdg2_vk.$archive")
  fi
  [ "$arg_viewer" = 1 ] && expected+=(bin/osdg2-viewer)
  local file
  for file in "${expected[@]}"; do
    [ -e "$prefix/$file" ] || fail "not installed: $file"
  done

  # find_package(osdg2): the namespaced targets, and the version file refuses a newer version.
  mkdir -p "$work/targets"
  cat >"$work/targets/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.21)
project(osdg2_targets LANGUAGES CXX)
find_package(osdg2 ${WANT} REQUIRED)
foreach(target IN LISTS TARGETS)
  if(NOT TARGET ${target})
    message(FATAL_ERROR "find_package(osdg2) defines no ${target}")
  endif()
endforeach()
CMAKE
  local targets="osdg2::stencil;osdg2::far;osdg2::osdg2"
  [ "$arg_vulkan" = 1 ] && targets="$targets;osdg2::vk"
  run_logged "$work/targets.log" cmake -S "$work/targets" -B "$work/targets/build" -G "$arg_generator" \
    -DCMAKE_CXX_COMPILER="$arg_cxx" -DCMAKE_PREFIX_PATH="$prefix" -DWANT=0.1 "-DTARGETS=$targets"
  if cmake -S "$work/targets" -B "$work/targets/newer" -G "$arg_generator" -DCMAKE_CXX_COMPILER="$arg_cxx" \
       -DCMAKE_PREFIX_PATH="$prefix" -DWANT=99.0 >"$work/newer.log" 2>&1; then
    fail "find_package(osdg2 99.0) succeeded against version $(grep -o 'PACKAGE_VERSION "[^"]*"' \
      "$prefix/$libdir/cmake/osdg2/osdg2ConfigVersion.cmake")"
  fi
  echo "find_package(osdg2): $targets; find_package(osdg2 99.0) refused"

  # The example against the package.
  write_points >"$work/points.txt"
  local example=$work/example
  run_logged "$work/example-configure.log" cmake -S "$arg_example" -B "$example" -G "$arg_generator" \
    -DCMAKE_CXX_COMPILER="$arg_cxx" -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix"
  grep -q "^osdg2_DIR:PATH=$prefix/" "$example/CMakeCache.txt" || fail "the example did not find the installed package"
  run_logged "$work/example-build.log" cmake --build "$example"
  "$example/limit_points" "$arg_mesh" "$work/points.txt" >"$work/example.txt"
  "$prefix/bin/osdg2" eval "$arg_mesh" --points "$work/points.txt" --out "$work/eval.txt"
  expect_same_surface "find_package(osdg2) example" "$work/example.txt" "$work/eval.txt"
  # Control: another cap variant is another surface, and the comparison sees it.
  "$prefix/bin/osdg2" eval "$arg_mesh" --points "$work/points.txt" --variant loop04 --out "$work/loop04.txt"
  local control
  control=$(max_difference "$work/example.txt" "$work/loop04.txt")
  awk -v d="$control" 'BEGIN { exit !(d > 1e-6) }' || fail "control: loop04 caps differ by only $control"
  echo "control: the same comparison against --variant loop04 differs by $control"

  # The example with pkg-config's flags instead of CMake.
  local flags
  flags=$(PKG_CONFIG_PATH="$prefix/$libdir/pkgconfig" pkg-config --cflags --libs osdg2) ||
    fail "pkg-config osdg2 failed"
  echo "pkg-config --cflags --libs osdg2: $flags"
  # shellcheck disable=SC2086 # the flags are words
  run_logged "$work/pkg-config-build.log" "$arg_cxx" -std=c++17 -O2 "$arg_example/limit_points.cpp" \
    -o "$work/limit_points_pc" $flags
  "$work/limit_points_pc" "$arg_mesh" "$work/points.txt" >"$work/example_pc.txt"
  expect_same_surface "pkg-config example" "$work/example_pc.txt" "$work/eval.txt"
}

# --- subproject ------------------------------------------------------------
mode_subproject() {
  [ "$arg_sanitize" = 1 ] && skip "builds its own osdg2 from source with its own flags; the ASan build adds nothing to it"
  local common=(-G "$arg_generator" -DCMAKE_CXX_COMPILER="$arg_cxx" -DOSDG2_SOURCE_DIR="$arg_source" --debug-find)

  # With Vulkan (the default): configures, and the shaders compile from osdg2's own source dir.
  run_logged "$work/vulkan-configure.log" cmake -S "$arg_example" -B "$work/vulkan" "${common[@]}"
  configure_log_mentions "$work/vulkan-configure.log" glslang &&
    configure_log_mentions "$work/vulkan-configure.log" vulkan ||
    fail "control: the Vulkan configure log never mentions glslang and Vulkan: the log check below would prove nothing"
  local cache=$work/vulkan/CMakeCache.txt setting
  for setting in "CMAKE_BUILD_TYPE:STRING=" "OSDG2_BUILD_TESTS:BOOL=OFF" "OSDG2_BUILD_VIEWER:BOOL=OFF" \
                 "OSDG2_INSTALL:BOOL=OFF"; do
    grep -q -x "$setting" "$cache" || fail "subproject: expected $setting, got $(grep "^${setting%%:*}:" "$cache")"
  done
  run_logged "$work/vulkan-shaders.log" cmake --build "$work/vulkan" --target osdg2_vk_shaders
  echo "subproject with Vulkan: configured (no forced build type; tests, viewer, install off), shaders built"

  # CPU-only: no glslang, Vulkan, GLFW or ImGui looked for; the example and the CLI build.
  local cpu=$work/cpu
  run_logged "$work/cpu-configure.log" cmake -S "$arg_example" -B "$cpu" "${common[@]}" \
    -DOSDG2_VULKAN=OFF -DOSDG2_BUILD_VIEWER=OFF
  if configure_log_mentions "$work/cpu-configure.log" "glslang|vulkan|glfw|imgui"; then
    grep -i -n -E "glslang|vulkan|glfw|imgui" "$work/cpu-configure.log" | head -n 5 >&2
    fail "the CPU-only configure looks for glslang, Vulkan, GLFW or ImGui"
  fi
  run_logged "$work/cpu-build.log" cmake --build "$cpu" --target limit_points osdg2 --parallel 2
  write_points >"$work/points.txt"
  "$cpu/limit_points" "$arg_mesh" "$work/points.txt" >"$work/example.txt"
  "$cpu/osdg2/bin/osdg2" eval "$arg_mesh" --points "$work/points.txt" --out "$work/eval.txt"
  expect_same_surface "add_subdirectory(osdg2) CPU-only example" "$work/example.txt" "$work/eval.txt"
  local status=0
  "$cpu/osdg2/bin/osdg2" eval "$arg_mesh" --points "$work/points.txt" --backend vulkan >"$work/no-vulkan.txt" 2>&1 ||
    status=$?
  [ "$status" = 3 ] && [ "$(wc -l <"$work/no-vulkan.txt")" = 1 ] && grep -q "no Vulkan back end in this build" \
    "$work/no-vulkan.txt" || fail "CPU-only eval --backend vulkan: exit $status, '$(cat "$work/no-vulkan.txt")'"
  echo "CPU-only CLI, eval --backend vulkan: exit 3, $(cat "$work/no-vulkan.txt")"
}

# --- cpu-only --------------------------------------------------------------
mode_cpu_only() {
  [ "$arg_sanitize" = 1 ] && skip "a configure-only check; the ASan build adds nothing to it"
  local common=(-G "$arg_generator" -DCMAKE_CXX_COMPILER="$arg_cxx" --debug-find)
  run_logged "$work/default.log" cmake -S "$arg_source" -B "$work/default" "${common[@]}"
  local word
  for word in glslang vulkan glfw imgui; do
    configure_log_mentions "$work/default.log" "$word" ||
      fail "control: the default configure log never mentions $word: the check below would prove nothing"
  done
  run_logged "$work/cpu.log" cmake -S "$arg_source" -B "$work/cpu" "${common[@]}" \
    -DOSDG2_VULKAN=OFF -DOSDG2_BUILD_VIEWER=OFF
  if configure_log_mentions "$work/cpu.log" "glslang|vulkan|glfw|imgui"; then
    grep -i -n -E "glslang|vulkan|glfw|imgui" "$work/cpu.log" | head -n 5 >&2
    fail "the CPU-only configure looks for glslang, Vulkan, GLFW or ImGui"
  fi
  grep -q "osdg2_vk\|osdg2-viewer\|vulkan_test" "$work/cpu/build.ninja" "$work/cpu/Makefile" 2>/dev/null &&
    fail "the CPU-only build still has Vulkan targets"
  echo "top-level configure: the default log mentions glslang, Vulkan, GLFW and ImGui;" \
    "-DOSDG2_VULKAN=OFF -DOSDG2_BUILD_VIEWER=OFF mentions none of them and has no Vulkan target"
}

# --- plugin ----------------------------------------------------------------
mode_plugin() {
  local sanitize=()
  [ "$arg_sanitize" = 1 ] && sanitize=(-fsanitize=address,undefined)
  IFS=';' read -r -a archives <<<"$arg_archives"
  IFS=';' read -r -a libraries <<<"$arg_libraries"
  run_logged "$work/plugin-link.log" "$arg_cxx" -shared -o "$work/plugin.so" "$arg_object" \
    -Wl,--whole-archive "${archives[@]}" -Wl,--no-whole-archive "${libraries[@]}" -pthread -Wl,--no-undefined \
    "${sanitize[@]}"
  echo "linked into a shared object: $(basename -a "${archives[@]}" | tr '\n' ' ')"
  "$arg_loader" "$work/plugin.so" 0 0.0625 0.125 >"$work/plugin.txt"
  printf '0 0.0625 0.125\n' >"$work/points.txt"
  "$arg_osdg2" eval --default --points "$work/points.txt" --out "$work/eval.txt"
  expect_same_surface "dlopen'ed plugin" "$work/plugin.txt" "$work/eval.txt"

  # Control: thread-local storage compiled without -fPIC cannot go into a shared object.
  printf 'thread_local int counter;\nint next() { return ++counter; }\n' >"$work/nopic.cpp"
  "$arg_cxx" -fno-pic -c "$work/nopic.cpp" -o "$work/nopic.o"
  if "$arg_cxx" -shared -o "$work/nopic.so" "$work/nopic.o" >"$work/nopic.log" 2>&1; then
    fail "control: a non-PIC object linked into a shared object: the link above proves nothing"
  fi
  grep -q "fPIC" "$work/nopic.log" || fail "control: unexpected link error: $(cat "$work/nopic.log")"
  echo "control: a non-PIC object fails: $(grep -m 1 -o 'relocation R_[A-Z0-9_]*' "$work/nopic.log")"
}

case "$mode" in
  install) mode_install ;;
  subproject) mode_subproject ;;
  cpu-only) mode_cpu_only ;;
  plugin) mode_plugin ;;
  *) fail "unknown mode '$mode'" ;;
esac
