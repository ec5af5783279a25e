# A program that uses osdg2 as an OpenSubdiv user would: against the installed
# package (-DCMAKE_PREFIX_PATH=<prefix>), or with osdg2's source tree as a
# subproject (-DOSDG2_SOURCE_DIR=<osdg2 checkout>).
cmake_minimum_required(VERSION 3.21)
project(limit_points LANGUAGES CXX)

set(OSDG2_SOURCE_DIR "" CACHE PATH "osdg2 source tree to build with add_subdirectory (empty: find_package)")
if(OSDG2_SOURCE_DIR)
  add_subdirectory(${OSDG2_SOURCE_DIR} osdg2)
else()
  find_package(osdg2 0.1 REQUIRED)
endif()

add_executable(limit_points limit_points.cpp)
target_link_libraries(limit_points PRIVATE osdg2::far)
