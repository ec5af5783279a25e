cmake_minimum_required(VERSION 3.21)
project(osdg2 VERSION 0.1.0 LANGUAGES CXX)

# Release by default when osdg2 is the project being built (the stencil tables
# and evaluators are numerical code); a parent project keeps its own choice.
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Static libraries too: plugins and engines link them into shared objects.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_RUNTIME_OUTPUT_DIRECTORY)
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endif()
list(PREPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/third_party/cmake)
include(GNUInstallDirs)

# OpenSubdiv's regression shapes: the tests' data and the benchmarks' and the
# viewer's default meshes, found through this path only.
set(OSDG2_SHAPES_DIR ${PROJECT_SOURCE_DIR}/third_party/opensubdiv-shapes CACHE PATH
    "Folder of OpenSubdiv's catmark_*.obj regression shapes")

# Tests, viewer and install rules are on when osdg2 is the top-level project,
# off when a parent project includes it with add_subdirectory().
option(OSDG2_VULKAN "Build the Vulkan compute back end osdg2::vk (needs glslangValidator and the Vulkan headers)" ON)
set(osdg2_viewer_default OFF)
if(PROJECT_IS_TOP_LEVEL AND OSDG2_VULKAN)
  set(osdg2_viewer_default ON)
endif()
option(OSDG2_BUILD_VIEWER "Build osdg2-viewer (GLFW + Vulkan + Dear ImGui; viewer/)" ${osdg2_viewer_default})
option(OSDG2_BUILD_TESTS "Build the GoogleTest suites" ${PROJECT_IS_TOP_LEVEL})
option(OSDG2_INSTALL "Generate the install rules and the CMake package" ${PROJECT_IS_TOP_LEVEL})
set(OSDG2_SANITIZE OFF CACHE STRING
    "Sanitizers: OFF, ON or address (AddressSanitizer + UndefinedBehaviorSanitizer), thread (ThreadSanitizer)")
option(OSDG2_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; see tools/fuzz.sh)" OFF)
if(OSDG2_BUILD_VIEWER AND NOT OSDG2_VULKAN)
  message(FATAL_ERROR "osdg2: OSDG2_BUILD_VIEWER=ON needs OSDG2_VULKAN=ON (the viewer renders with Vulkan)")
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wno-deprecated-copy)
if(OSDG2_SANITIZE STREQUAL "thread")
  set(OSDG2_SANITIZE_FLAGS -fsanitize=thread)
  add_compile_options(${OSDG2_SANITIZE_FLAGS} -fno-omit-frame-pointer)
  add_link_options(${OSDG2_SANITIZE_FLAGS})
elseif(OSDG2_SANITIZE)
  set(OSDG2_SANITIZE_FLAGS -fsanitize=address,undefined)
  add_compile_options(${OSDG2_SANITIZE_FLAGS} -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(${OSDG2_SANITIZE_FLAGS})
endif()

if(OSDG2_FUZZ)
  # Every library instrumented for coverage and the sanitizers; the fuzzer
  # executables add libFuzzer's main (tests/fuzz).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_subdirectory(plugin)

if(OSDG2_BUILD_TESTS)
  enable_testing()
  # The minimal engine host (docs/engines.md), which export_test runs.
  add_subdirectory(examples/engine_host)
  add_subdirectory(tests)
endif()

if(OSDG2_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(EXISTS ${PROJECT_SOURCE_DIR}/scratch/CMakeLists.txt AND OSDG2_SCRATCH)
  add_subdirectory(scratch)
endif()

if(OSDG2_BUILD_VIEWER)
  add_subdirectory(viewer)
endif()

if(OSDG2_INSTALL)
  include(cmake/install.cmake)
endif()
