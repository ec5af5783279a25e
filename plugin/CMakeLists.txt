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

# OpenSubdiv bridge: base cages and Far tables; no Vulkan.
find_package(OpenSubdiv REQUIRED)
add_library(osdg2_far STATIC
  src/far/mesh.cpp
  src/far/patch_table.cpp
  src/osd/cpu_evaluator.cpp
  src/far/export_table.cpp
  src/osd/edge_continuity.cpp
  src/osd/fairness.cpp
)
target_include_directories(osdg2_far PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(osdg2_far PUBLIC osdg2_stencil OpenSubdiv::osdCPU)
target_link_libraries(osdg2 PRIVATE osdg2_far)

# CPU tessellation (the reference for the Vulkan one).
target_sources(osdg2_far PRIVATE src/osd/tessellation.cpp)
