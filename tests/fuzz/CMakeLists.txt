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
