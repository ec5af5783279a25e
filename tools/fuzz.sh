#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz (clang, -fsanitize=fuzzer,
# address,undefined) in build-fuzz/ and runs each: first its regression
# inputs (tests/fuzz/regressions/TARGET/), then fuzzing for the given time
# from its seed corpus (tests/fuzz/corpus/TARGET/, and for obj OpenSubdiv's
# shapes and tests/data/malformed, for points tests/data/malformed), with
# TARGET.dict when present. A crash stops with a non-zero exit and leaves
# the input in build-fuzz/crashes/TARGET/; copy it into regressions/TARGET/.
# Usage: tools/fuzz.sh [--seconds N] [TARGET...]   (default 60 s, every target)
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=60
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --seconds=*) seconds="${1#--seconds=}"; shift ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done
if [ ${#targets[@]} -eq 0 ]; then
  for source in tests/fuzz/*_fuzzer.cpp; do
    name=$(basename "$source" .cpp)
    targets+=("${name%_fuzzer}")
  done
fi

bash tools/install-deps.sh
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ "${launcher[@]}" -DOSDG2_FUZZ=ON -DOSDG2_BUILD_TESTS=OFF -DOSDG2_BUILD_VIEWER=OFF >/dev/null
ninja -C build-fuzz "${targets[@]/%/_fuzzer}"

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
for target in "${targets[@]}"; do
  fuzzer=build-fuzz/bin/${target}_fuzzer
  corpus=build-fuzz/corpus/$target
  crashes=build-fuzz/crashes/$target
  mkdir -p "$corpus" "$crashes"
  regressions=(tests/fuzz/regressions/"$target"/*)
  if [ -e "${regressions[0]}" ]; then
    echo "fuzz: $target: ${#regressions[@]} regression inputs" >&2
    "$fuzzer" "${regressions[@]}" >/dev/null 2>&1 || { "$fuzzer" "${regressions[@]}"; exit 1; }
  fi
  dictionary=()
  [ -f "tests/fuzz/$target.dict" ] && dictionary=(-dict="tests/fuzz/$target.dict")
  seeds=()
  case "$target" in
    obj) seeds=(third_party/opensubdiv-shapes tests/data/malformed) ;;
    points) seeds=(tests/data/malformed) ;;
  esac
  [ -d "tests/fuzz/corpus/$target" ] && seeds+=("tests/fuzz/corpus/$target")
  echo "fuzz: $target for $seconds s" >&2
  log=build-fuzz/$target.log
  status=0
  "$fuzzer" "${dictionary[@]}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$crashes/" "$corpus" "${seeds[@]}" >"$log" 2>&1 || status=$?
  if [ "$status" -ne 0 ]; then
    tail -n 60 "$log" >&2
    echo "fuzz: $target failed (exit $status); the input is in $crashes/, the log in $log" >&2
    exit "$status"
  fi
  grep -E "^Done|number_of_executed_units|new_units_added|peak_rss" "$log" >&2
done
