# The minimal engine host (docs/engines.md): the export reader only, no
# osdg2. Builds inside osdg2's tree or on its own:
#   cmake -S examples/engine_host -B build-host && cmake --build build-host
cmake_minimum_required(VERSION 3.20)
if(NOT PROJECT_NAME)
  project(osdg2_engine_host LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
endif()
add_executable(engine_host engine_host.cpp)
target_include_directories(engine_host PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../tools/export_reader)
