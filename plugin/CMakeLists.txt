# Stencil math: no OpenSubdiv, no Vulkan.
add_library(osdg2_stencil STATIC
  src/stencil/bernstein.cpp
  src/stencil/cap_stencil.cpp
  src/stencil/continuity.cpp
)
target_include_directories(osdg2_stencil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osdg2_stencil PUBLIC Eigen3::Eigen)
find_package(Threads REQUIRED)
target_link_libraries(osdg2_stencil PUBLIC Threads::Threads)

# Command-line tool.
add_executable(osdg2
  cli/main.cpp
  cli/stencil_command.cpp
  cli/bench_command.cpp
  cli/surface.cpp
  cli/info_command.cpp
  cli/export_command.cpp
  cli/eval_command.cpp
  cli/fairness_command.cpp
)
target_include_directories(osdg2 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_compile_definitions(osdg2 PRIVATE OSDG2_SHAPES_DIR="${OSDG2_SHAPES_DIR}")

# OpenSubdiv bridge: base cages and Far tables; no Vulkan.
find_package(OpenSubdiv REQUIRED)
add_library(osdg2_far STATIC
  src/far/mesh.cpp
  src/far/patch_table.cpp
  src/far/patch_table_builder.cpp
  src/far/base_level.cpp
  src/far/vertex_classification.cpp
  src/far/two_ring.cpp
  src/far/vertex_stencils.cpp
  src/far/local_points.cpp
  src/far/cap_composition.cpp
  src/osd/cpu_evaluator.cpp
  src/far/export_table.cpp
  src/far/face_varying.cpp
  src/osd/edge_continuity.cpp
  src/osd/fairness.cpp
)
target_include_directories(osdg2_far PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osdg2_far PUBLIC osdg2_stencil OpenSubdiv::osdCPU)
target_link_libraries(osdg2 PRIVATE osdg2_far)

# CPU tessellation (the reference for the Vulkan one).
target_sources(osdg2_far PRIVATE src/osd/tessellation.cpp)

# Vulkan compute back end. The shaders (../shaders) are compiled to SPIR-V at
# build time and embedded as uint32_t arrays in generated headers (build dir
# only). The loader is opened at run time (dlopen), so only the headers are
# needed to build.
find_program(OSDG2_GLSLANG_VALIDATOR glslangValidator REQUIRED)
find_path(OSDG2_VULKAN_INCLUDE_DIR vulkan/vulkan.h REQUIRED)
set(OSDG2_SHADER_DIR ${PROJECT_SOURCE_DIR}/shaders)
set(OSDG2_SPIRV_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated/shaders)
set(OSDG2_SPIRV_HEADERS)
# Each shader in float (_f32) and double (_f64, -DOSDG2_DOUBLE).
foreach(shader stencils eval_patches tessellate)
  foreach(precision f32 f64)
    set(defines)
    if(precision STREQUAL "f64")
      set(defines -DOSDG2_DOUBLE)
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
endforeach()
add_library(osdg2_vk STATIC src/vk/context.cpp src/vk/evaluator.cpp ${OSDG2_SPIRV_HEADERS})
target_include_directories(osdg2_vk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${OSDG2_VULKAN_INCLUDE_DIR}
                           PRIVATE ${OSDG2_SPIRV_DIR})
target_link_libraries(osdg2_vk PUBLIC osdg2_far ${CMAKE_DL_LIBS})
target_link_libraries(osdg2 PRIVATE osdg2_vk)
target_sources(osdg2 PRIVATE cli/tessellate_command.cpp cli/gltf_output.cpp cli/bench_vulkan_command.cpp)
# glTF output of `osdg2 tessellate` (Debian: libtinygltf-dev, libmeshoptimizer-dev).
find_package(TinyGLTF REQUIRED)
find_package(meshoptimizer REQUIRED)
target_link_libraries(osdg2 PRIVATE TinyGLTF::TinyGLTF meshoptimizer::meshoptimizer)
