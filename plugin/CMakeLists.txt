# The libraries: static unless BUILD_SHARED_LIBS, position-independent either
# way (CMAKE_POSITION_INDEPENDENT_CODE). Targets osdg2_<name>, files
# libosdg2_<name>.a (or .so), used as osdg2::<name> (ALIAS here, EXPORT_NAME
# in the installed package).
function(osdg2_library name)
  add_library(osdg2_${name} ${ARGN})
  add_library(osdg2::${name} ALIAS osdg2_${name})
  set_target_properties(osdg2_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(osdg2_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
endfunction()

# Stencil math: no OpenSubdiv, no Vulkan. The public headers include
# <Eigen/Dense>, so Eigen is a usage requirement.
osdg2_library(stencil
  src/stencil/bernstein.cpp
  src/stencil/cap_construction.cpp
  src/stencil/boundary_cap_stencil.cpp
  src/stencil/cap_stencil.cpp
  src/stencil/spectral_cap.cpp
  src/stencil/boundary_continuity.cpp
  src/stencil/continuity.cpp
)
target_compile_features(osdg2_stencil PUBLIC cxx_std_17)
target_link_libraries(osdg2_stencil PUBLIC Eigen3::Eigen Threads::Threads)
if(OSDG2_SANITIZE)
  # Whoever links the instrumented libraries needs the sanitizer runtimes.
  target_link_options(osdg2_stencil INTERFACE ${OSDG2_SANITIZE_FLAGS})
endif()

# Command-line tool.
add_executable(osdg2
  cli/main.cpp
  cli/stencil_command.cpp
  cli/bench_command.cpp
  cli/surface.cpp
  cli/info_command.cpp
  cli/export_command.cpp
  cli/eval_command.cpp
  cli/points_file.cpp
  cli/fairness_command.cpp
  cli/tessellate_command.cpp
)
target_include_directories(osdg2 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_compile_definitions(osdg2 PRIVATE OSDG2_SHAPES_DIR="${OSDG2_SHAPES_DIR}"
                           OSDG2_VULKAN=$<BOOL:${OSDG2_VULKAN}>)

# OpenSubdiv bridge: base cages and Far tables; no Vulkan.
find_package(OpenSubdiv REQUIRED)
osdg2_library(far
  src/far/mesh.cpp
  src/far/patch_table.cpp
  src/far/patch_table_builder.cpp
  src/far/base_level.cpp
  src/far/vertex_classification.cpp
  src/far/two_ring.cpp
  src/far/vertex_stencils.cpp
  src/far/local_points.cpp
  src/far/cap_composition.cpp
  src/far/low_pass.cpp
  src/far/base_cage_stencils.cpp
  src/far/table_memory.cpp
  src/far/stencil_table_factory.cpp
  src/osd/cpu_evaluator.cpp
  src/far/export_table.cpp
  src/far/face_varying.cpp
  src/far/resource_limits.cpp
  src/far/output_file.cpp
  src/osd/edge_continuity.cpp
  src/osd/low_pass.cpp
  src/osd/fairness.cpp
)
target_link_libraries(osdg2_far PUBLIC osdg2_stencil OpenSubdiv::osdCPU)
target_link_libraries(osdg2 PRIVATE osdg2_far)

# CPU tessellation (the reference for the Vulkan one).
target_sources(osdg2_far PRIVATE src/osd/tessellation.cpp src/osd/adaptive_tessellation.cpp)

# Batched (vectorized) and threaded CPU evaluators: OpenMP (GCC's libgomp)
# and oneTBB. Link-only for the library's users.
find_package(OpenMP REQUIRED)
find_package(TBB REQUIRED)
target_sources(osdg2_far PRIVATE src/osd/simd_evaluator.cpp src/osd/omp_evaluator.cpp src/osd/tbb_evaluator.cpp)
target_link_libraries(osdg2_far PRIVATE OpenMP::OpenMP_CXX TBB::tbb)

# osdg2::osdg2: every library of this build.
add_library(osdg2_all INTERFACE)
add_library(osdg2::osdg2 ALIAS osdg2_all)
set_target_properties(osdg2_all PROPERTIES EXPORT_NAME osdg2)
target_link_libraries(osdg2_all INTERFACE osdg2_far)

# Vulkan compute back end. The shaders (../shaders) are compiled to SPIR-V at
# build time and embedded as uint32_t arrays in generated headers (build dir
# only). The loader is opened at run time (dlopen): only the headers are used
# (Vulkan::Headers; FindVulkan also wants the loader's development library,
# which Debian ships with them in libvulkan-dev).
if(OSDG2_VULKAN)
  find_program(OSDG2_GLSLANG_VALIDATOR glslangValidator REQUIRED)
  find_package(Vulkan REQUIRED)
  set(OSDG2_SHADER_DIR ${PROJECT_SOURCE_DIR}/shaders)
  set(OSDG2_SPIRV_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated/shaders)
  set(OSDG2_SPIRV_HEADERS)
  # Each shader in float (_f32) and double (_f64, -DOSDG2_DOUBLE); the
  # stencils and the spectral caps also with float pairs summed in double (_f32d).
  foreach(variant stencils:f32 stencils:f64 stencils:f32d spectral_caps:f32 spectral_caps:f64 spectral_caps:f32d
                  eval_patches:f32 eval_patches:f64 tessellate:f32 tessellate:f64)
    string(REPLACE ":" ";" parts ${variant})
    list(GET parts 0 shader)
    list(GET parts 1 precision)
    set(defines)
    if(precision STREQUAL "f64")
      set(defines -DOSDG2_DOUBLE)
    elseif(precision STREQUAL "f32d")
      set(defines -DOSDG2_ACCUMULATE_DOUBLE)
    endif()
    set(header ${OSDG2_SPIRV_DIR}/${shader}_${precision}.spv.h)
    add_custom_command(
      OUTPUT ${header}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${OSDG2_SPIRV_DIR}
      COMMAND ${OSDG2_GLSLANG_VALIDATOR} -V --target-env vulkan1.1 ${defines} -I${OSDG2_SHADER_DIR}
              --vn osdg2_spv_${shader}_${precision} -o ${header} ${OSDG2_SHADER_DIR}/${shader}.comp
      DEPENDS ${OSDG2_SHADER_DIR}/${shader}.comp ${OSDG2_SHADER_DIR}/patch_eval.glsl
      COMMENT "glslangValidator ${shader}.comp (${precision})"
      VERBATIM)
    list(APPEND OSDG2_SPIRV_HEADERS ${header})
  endforeach()
  add_custom_target(osdg2_vk_shaders DEPENDS ${OSDG2_SPIRV_HEADERS})
  osdg2_library(vk src/vk/context.cpp src/vk/evaluator.cpp)
  add_dependencies(osdg2_vk osdg2_vk_shaders)
  target_include_directories(osdg2_vk PRIVATE ${OSDG2_SPIRV_DIR})
  target_link_libraries(osdg2_vk PUBLIC osdg2_far Vulkan::Headers PRIVATE ${CMAKE_DL_LIBS})
  target_link_libraries(osdg2 PRIVATE osdg2_vk)
  target_link_libraries(osdg2_all INTERFACE osdg2_vk)
  target_sources(osdg2 PRIVATE cli/bench_vulkan_command.cpp)
endif()

# glTF output of `osdg2 tessellate` (Debian: libtinygltf-dev, libmeshoptimizer-dev).
target_sources(osdg2 PRIVATE cli/gltf_output.cpp)
find_package(TinyGLTF REQUIRED)
find_package(meshoptimizer REQUIRED)
target_link_libraries(osdg2 PRIVATE TinyGLTF::TinyGLTF meshoptimizer::meshoptimizer)
