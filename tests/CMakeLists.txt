find_package(GTest REQUIRED)
include(GoogleTest)

# Real test data: OpenSubdiv's regression shapes (third_party/opensubdiv-shapes).
set(OSDG2_MESH_DIR ${OSDG2_SHAPES_DIR})

function(osdg2_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    OSDG2_MESH_DIR="${OSDG2_MESH_DIR}"
    OSDG2_BINARY="$<TARGET_FILE:osdg2>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

osdg2_add_test(stencil_test stencil_test.cpp)
target_link_libraries(stencil_test PRIVATE osdg2_stencil)

osdg2_add_test(cli_stencil_test cli_stencil_test.cpp)
target_link_libraries(cli_stencil_test PRIVATE osdg2_stencil)
add_dependencies(cli_stencil_test osdg2)

osdg2_add_test(mesh_test mesh_test.cpp)
target_link_libraries(mesh_test PRIVATE osdg2_far)

osdg2_add_test(export_test export_test.cpp)
target_link_libraries(export_test PRIVATE osdg2_far)
add_dependencies(export_test osdg2)

osdg2_add_test(cli_mesh_test cli_mesh_test.cpp)
target_link_libraries(cli_mesh_test PRIVATE osdg2_far)
add_dependencies(cli_mesh_test osdg2)

osdg2_add_test(patch_table_test patch_table_test.cpp)
target_link_libraries(patch_table_test PRIVATE osdg2_far)

osdg2_add_test(tessellation_test tessellation_test.cpp)
target_link_libraries(tessellation_test PRIVATE osdg2_far)

osdg2_add_test(cage_update_test cage_update_test.cpp)
target_link_libraries(cage_update_test PRIVATE osdg2_far)

osdg2_add_test(malformed_corpus_test malformed_corpus_test.cpp)
target_compile_definitions(malformed_corpus_test PRIVATE OSDG2_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(malformed_corpus_test osdg2)

# Vulkan back end; the test selects lavapipe itself (VK_ICD_FILENAMES) unless
# VK_ICD_FILENAMES, VK_DRIVER_FILES or OSDG2_VK_DEVICE is set.
if(OSDG2_VULKAN)
  osdg2_add_test(vulkan_test vulkan_test.cpp)
  target_link_libraries(vulkan_test PRIVATE osdg2_vk)
  add_dependencies(vulkan_test osdg2)
endif()

osdg2_add_test(fairness_test fairness_test.cpp)
target_link_libraries(fairness_test PRIVATE osdg2_far)

# osdg2-viewer end to end (screenshots, golden images in tests/golden, window under xvfb-run).
if(OSDG2_BUILD_VIEWER)
  osdg2_add_test(viewer_test viewer_test.cpp)
  find_path(OSDG2_STB_INCLUDE_DIR stb_image.h PATH_SUFFIXES stb REQUIRED)
  target_include_directories(viewer_test PRIVATE ${OSDG2_STB_INCLUDE_DIR})
  target_compile_definitions(viewer_test PRIVATE
    OSDG2_VIEWER_BINARY="$<TARGET_FILE:osdg2-viewer>"
    OSDG2_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
  add_dependencies(viewer_test osdg2-viewer)
endif()
