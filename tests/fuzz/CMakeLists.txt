# libFuzzer targets (tools/fuzz.sh builds this folder with clang and
# OSDG2_FUZZ=ON): one executable per <target>_fuzzer.cpp, its seed corpus in
# corpus/<target>/, its dictionary in <target>.dict (optional), the inputs
# that once crashed it in regressions/<target>/.
function(osdg2_add_fuzzer target)
  add_executable(${target}_fuzzer ${target}_fuzzer.cpp)
  target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${target}_fuzzer PRIVATE ${ARGN})
endfunction()

osdg2_add_fuzzer(export_reader)  # header-only: no library

# The OBJ reader, topology validation and the patch table.
osdg2_add_fuzzer(obj osdg2_far)

# The points file of `osdg2 eval` (the CLI's parser, compiled in).
osdg2_add_fuzzer(points osdg2_far)
target_sources(points_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/plugin/cli/points_file.cpp)
target_include_directories(points_fuzzer PRIVATE ${PROJECT_SOURCE_DIR}/plugin/cli)
target_compile_definitions(points_fuzzer PRIVATE OSDG2_FUZZ_CUBE="${OSDG2_SHAPES_DIR}/catmark_cube.obj")
