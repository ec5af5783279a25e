cmake_minimum_required(VERSION 3.20)
project(osdg2 VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the stencil tables and evaluators are numerical code.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/third_party/cmake)

# OpenSubdiv's regression shapes: the tests' data and the benchmarks' and the
# viewer's default meshes, found through this path only.
set(OSDG2_SHAPES_DIR ${PROJECT_SOURCE_DIR}/third_party/opensubdiv-shapes CACHE PATH
    "Folder of OpenSubdiv's catmark_*.obj regression shapes")

option(OSDG2_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(OSDG2_BUILD_TESTS "Build the GoogleTest suites" ON)
option(OSDG2_BUILD_VIEWER "Build osdg2-viewer (GLFW + Vulkan + Dear ImGui; viewer/)" ON)
option(OSDG2_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; see tools/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wno-deprecated-copy)
if(OSDG2_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(OSDG2_FUZZ)
  # Every library instrumented for coverage and the sanitizers; the fuzzer
  # executables add libFuzzer's main (tests/fuzz).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)

add_subdirectory(plugin)
add_subdirectory(examples/engine_host)

if(OSDG2_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(OSDG2_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(EXISTS ${CMAKE_SOURCE_DIR}/scratch/CMakeLists.txt AND OSDG2_SCRATCH)
  add_subdirectory(scratch)
endif()

if(OSDG2_BUILD_VIEWER)
  add_subdirectory(viewer)
endif()
