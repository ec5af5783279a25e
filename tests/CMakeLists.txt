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

osdg2_add_test(spectral_cap_test spectral_cap_test.cpp)
target_link_libraries(spectral_cap_test PRIVATE osdg2_stencil)

# Boundary and crease caps; links OpenSubdiv (osdg2_far) for the limit surface it is measured against.
osdg2_add_test(boundary_stencil_test boundary_stencil_test.cpp)
target_link_libraries(boundary_stencil_test PRIVATE osdg2_far)

osdg2_add_test(cli_stencil_test cli_stencil_test.cpp)
target_link_libraries(cli_stencil_test PRIVATE osdg2_stencil)
add_dependencies(cli_stencil_test osdg2)

osdg2_add_test(mesh_test mesh_test.cpp)
target_link_libraries(mesh_test PRIVATE osdg2_far)

osdg2_add_test(export_test export_test.cpp)
target_link_libraries(export_test PRIVATE osdg2_far)
target_compile_definitions(export_test PRIVATE OSDG2_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz"
  OSDG2_ENGINE_HOST="$<TARGET_FILE:engine_host>")
add_dependencies(export_test engine_host)
add_dependencies(export_test osdg2)

osdg2_add_test(cli_mesh_test cli_mesh_test.cpp)
target_link_libraries(cli_mesh_test PRIVATE osdg2_far)
add_dependencies(cli_mesh_test osdg2)

osdg2_add_test(patch_table_test patch_table_test.cpp)
target_link_libraries(patch_table_test PRIVATE osdg2_far)

osdg2_add_test(drop_in_test drop_in_test.cpp)
target_link_libraries(drop_in_test PRIVATE osdg2_far)
# examples/osd_port: an OpenSubdiv program and its osdg2 port; drop_in_test runs both.
find_package(OpenSubdiv REQUIRED)
add_executable(osd_port_opensubdiv ${CMAKE_CURRENT_SOURCE_DIR}/../examples/osd_port/opensubdiv.cpp)
target_link_libraries(osd_port_opensubdiv PRIVATE OpenSubdiv::osdCPU)
# OpenSubdiv's Far::StencilTableFactory::Create (inline in its header) casts
# the float table it builds down to Far::StencilTable, which UBSan's vptr
# check reports; the program is OpenSubdiv's usual code and stays as it is.
if(OSDG2_SANITIZE)
  target_compile_options(osd_port_opensubdiv PRIVATE -fno-sanitize=vptr)
endif()
add_executable(osd_port_osdg2 ${CMAKE_CURRENT_SOURCE_DIR}/../examples/osd_port/osdg2.cpp)
target_link_libraries(osd_port_osdg2 PRIVATE osdg2_far)
target_compile_definitions(drop_in_test PRIVATE
  OSD_PORT_OPENSUBDIV="$<TARGET_FILE:osd_port_opensubdiv>" OSD_PORT_OSDG2="$<TARGET_FILE:osd_port_osdg2>")
add_dependencies(drop_in_test osd_port_opensubdiv osd_port_osdg2)

osdg2_add_test(boundary_caps_test boundary_caps_test.cpp)
target_link_libraries(boundary_caps_test PRIVATE osdg2_far)

osdg2_add_test(tessellation_test tessellation_test.cpp)
target_link_libraries(tessellation_test PRIVATE osdg2_far)

osdg2_add_test(evaluator_test evaluator_test.cpp)
target_link_libraries(evaluator_test PRIVATE osdg2_far)

osdg2_add_test(cage_update_test cage_update_test.cpp)
target_link_libraries(cage_update_test PRIVATE osdg2_far)

# Resource limits: every refused input, one line with the limit.
osdg2_add_test(limits_test limits_test.cpp)
target_link_libraries(limits_test PRIVATE osdg2_far)
add_dependencies(limits_test osdg2)

# Thread safety: eight threads building and evaluating tables at once. In
# every build; label tsan for the ThreadSanitizer build (tools/test.sh
# --thread, build-tsan/), where a report halts the process.
add_executable(thread_safety_test thread_safety_test.cpp)
target_link_libraries(thread_safety_test PRIVATE osdg2_far GTest::gtest GTest::gtest_main)
target_include_directories(thread_safety_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(thread_safety_test PRIVATE OSDG2_MESH_DIR="${OSDG2_MESH_DIR}")
gtest_discover_tests(thread_safety_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS tsan
                     ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1")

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

if(OSDG2_VULKAN)
  # The export's reference shaders (shaders/export): the GLSL compiled with
  # glslangValidator, the HLSL with its HLSL front end (-D), both to SPIR-V
  # headers for export_shader_test, which runs them on lavapipe against the
  # stand-alone reader (tools/export_reader).
  set(OSDG2_EXPORT_SHADER_DIR ${PROJECT_SOURCE_DIR}/shaders/export)
  set(OSDG2_EXPORT_SPIRV_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated/export_shaders)
  file(GLOB OSDG2_EXPORT_SHADER_SOURCES ${OSDG2_EXPORT_SHADER_DIR}/*)
  set(OSDG2_EXPORT_SPIRV_HEADERS)
  # name | source | glslangValidator arguments (HLSL: entry point, renamed to main)
  foreach(spec
      "glsl_stencils|stencils.comp|"
      "glsl_evaluate|evaluate.comp|"
      "glsl_tessellate_vertices|tessellate_vertices.comp|"
      "glsl_tessellate_triangles|tessellate_triangles.comp|"
      "hlsl_stencils|stencils.hlsl|-D,-S,comp,-DOSDG2_SPIRV,-e,main,--source-entrypoint,Stencils"
      "hlsl_evaluate|evaluate.hlsl|-D,-S,comp,-DOSDG2_SPIRV,-e,main,--source-entrypoint,Evaluate"
      "hlsl_tessellate_vertices|tessellate.hlsl|-D,-S,comp,-DOSDG2_SPIRV,-e,main,--source-entrypoint,TessellateVertices"
      "hlsl_tessellate_triangles|tessellate.hlsl|-D,-S,comp,-DOSDG2_SPIRV,-DOSDG2_TRIANGLES,-e,main,--source-entrypoint,TessellateTriangles")
    string(REPLACE "|" ";" parts "${spec}")
    list(GET parts 0 name)
    list(GET parts 1 source)
    list(LENGTH parts count)
    set(arguments)
    if(count GREATER 2)
      list(GET parts 2 arguments)
      string(REPLACE "," ";" arguments "${arguments}")
    endif()
    set(header ${OSDG2_EXPORT_SPIRV_DIR}/${name}.spv.h)
    add_custom_command(
      OUTPUT ${header}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${OSDG2_EXPORT_SPIRV_DIR}
      COMMAND ${OSDG2_GLSLANG_VALIDATOR} -V --target-env vulkan1.1 ${arguments} -I${OSDG2_EXPORT_SHADER_DIR}
              --vn osdg2_export_spv_${name} -o ${header} ${OSDG2_EXPORT_SHADER_DIR}/${source}
      DEPENDS ${OSDG2_EXPORT_SHADER_SOURCES}
      COMMENT "glslangValidator shaders/export/${source} (${name})"
      VERBATIM)
    list(APPEND OSDG2_EXPORT_SPIRV_HEADERS ${header})
  endforeach()
  osdg2_add_test(export_shader_test export_shader_test.cpp ${OSDG2_EXPORT_SPIRV_HEADERS})
  target_link_libraries(export_shader_test PRIVATE osdg2_vk)
  target_include_directories(export_shader_test PRIVATE ${OSDG2_EXPORT_SPIRV_DIR})
  add_dependencies(export_shader_test osdg2)
endif()

# glTF output of `osdg2 tessellate`, validated by Khronos's glTF validator
# (npm gltf-validator, installed into the build folder by the test itself).
osdg2_add_test(gltf_test gltf_test.cpp)
find_package(TinyGLTF REQUIRED)
target_link_libraries(gltf_test PRIVATE osdg2_far TinyGLTF::TinyGLTF)
target_compile_definitions(gltf_test PRIVATE
  OSDG2_GLTF_VALIDATOR_DIR="${CMAKE_BINARY_DIR}/gltf-validator"
  OSDG2_GLTF_VALIDATE_JS="${CMAKE_CURRENT_SOURCE_DIR}/gltf_validate.js")
add_dependencies(gltf_test osdg2)

# Packaging (label `package`, tests/package/package_test.sh): osdg2 as other
# projects use it. These configure and build whole projects in temporary
# folders: `install` uses this tree's `cmake --install`, `subproject` builds
# the CPU library and CLI once more (skipped under OSDG2_SANITIZE, as is the
# configure-only `cpu_only`).
set(osdg2_package_test ${CMAKE_CURRENT_SOURCE_DIR}/package/package_test.sh)
set(osdg2_package_tests package.subproject package.cpu_only package.plugin)
set(osdg2_package_common
  cxx=${CMAKE_CXX_COMPILER} generator=${CMAKE_GENERATOR} sanitize=$<BOOL:${OSDG2_SANITIZE}>
  example=${PROJECT_SOURCE_DIR}/examples/limit_points mesh=${OSDG2_MESH_DIR}/catmark_cube.obj)
if(OSDG2_INSTALL)
  add_test(NAME package.install COMMAND bash ${osdg2_package_test} install ${osdg2_package_common}
           build=${PROJECT_BINARY_DIR} libdir=${CMAKE_INSTALL_LIBDIR} shared=$<BOOL:${BUILD_SHARED_LIBS}>
           vulkan=$<BOOL:${OSDG2_VULKAN}> viewer=$<BOOL:${OSDG2_BUILD_VIEWER}>)
  set_tests_properties(package.install PROPERTIES TIMEOUT 300)
  list(APPEND osdg2_package_tests package.install)
endif()
add_test(NAME package.subproject COMMAND bash ${osdg2_package_test} subproject ${osdg2_package_common}
         source=${PROJECT_SOURCE_DIR})
add_test(NAME package.cpu_only COMMAND bash ${osdg2_package_test} cpu-only ${osdg2_package_common}
         source=${PROJECT_SOURCE_DIR})
# COST: started first in a fresh tree (no CTest timings yet), beside the suites rather than after them.
set_tests_properties(package.subproject PROPERTIES TIMEOUT 900 COST 1000)
set_tests_properties(package.cpu_only PROPERTIES TIMEOUT 120)

# The plugin links the static libraries' own dependencies by hand, the threaded
# evaluators' oneTBB and OpenMP included.
find_package(TBB REQUIRED)
find_package(OpenMP REQUIRED)
add_library(osdg2_plugin_probe OBJECT package/plugin_probe.cpp)
target_link_libraries(osdg2_plugin_probe PRIVATE osdg2_far)
add_executable(plugin_loader package/plugin_loader.cpp)
target_link_libraries(plugin_loader PRIVATE ${CMAKE_DL_LIBS})
set(osdg2_plugin_archives $<TARGET_FILE:osdg2_far> $<TARGET_FILE:osdg2_stencil>)
if(OSDG2_VULKAN)
  list(PREPEND osdg2_plugin_archives $<TARGET_FILE:osdg2_vk>)
endif()
add_test(NAME package.plugin COMMAND bash ${osdg2_package_test} plugin ${osdg2_package_common}
         object=$<TARGET_OBJECTS:osdg2_plugin_probe> loader=$<TARGET_FILE:plugin_loader>
         osdg2=$<TARGET_FILE:osdg2> "archives=${osdg2_plugin_archives}"
         "libraries=${OpenSubdiv_CPU_LIBRARY};$<TARGET_LINKER_FILE:TBB::tbb>;${OpenMP_CXX_FLAGS};-l${CMAKE_DL_LIBS}")
set_tests_properties(package.plugin PROPERTIES TIMEOUT 120)
set_tests_properties(${osdg2_package_tests} PROPERTIES LABELS package SKIP_RETURN_CODE 77)

# The low-pass option (issue 15): tables, measurements and the command line.
osdg2_add_test(low_pass_test low_pass_test.cpp)
target_link_libraries(low_pass_test PRIVATE osdg2_far)
add_dependencies(low_pass_test osdg2)
