# `cmake --install <build> --prefix P`: headers, libraries, tools, the CMake
# package (osdg2::stencil, osdg2::far, osdg2::vk, osdg2::osdg2) and osdg2.pc.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(osdg2_libraries osdg2_stencil osdg2_far)
set(osdg2_tools osdg2)
if(OSDG2_VULKAN)
  list(APPEND osdg2_libraries osdg2_vk)
endif()
if(OSDG2_BUILD_VIEWER)
  list(APPEND osdg2_tools osdg2-viewer)
endif()

set(osdg2_header_filter)
if(NOT OSDG2_VULKAN)
  set(osdg2_header_filter PATTERN vk EXCLUDE)
endif()
install(DIRECTORY plugin/include/osdg2 DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} ${osdg2_header_filter})
install(TARGETS ${osdg2_libraries} osdg2_all EXPORT osdg2Targets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(BUILD_SHARED_LIBS)
  # Installed, the tools and the libraries find the libraries in the same prefix.
  set_target_properties(${osdg2_tools} PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
  set_target_properties(${osdg2_libraries} PROPERTIES INSTALL_RPATH "$ORIGIN")
endif()
install(TARGETS ${osdg2_tools} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

set(osdg2_package_dir ${CMAKE_INSTALL_LIBDIR}/cmake/osdg2)
install(EXPORT osdg2Targets NAMESPACE osdg2:: DESTINATION ${osdg2_package_dir})
configure_package_config_file(cmake/osdg2Config.cmake.in ${PROJECT_BINARY_DIR}/osdg2Config.cmake
                              INSTALL_DESTINATION ${osdg2_package_dir})
# 0.x: a minor version may change the interface.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/osdg2ConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/osdg2Config.cmake ${PROJECT_BINARY_DIR}/osdg2ConfigVersion.cmake
              third_party/cmake/FindOpenSubdiv.cmake
        DESTINATION ${osdg2_package_dir})

# pkg-config: the same libraries and their dependencies, relative to the .pc file.
file(RELATIVE_PATH osdg2_pc_prefix /${CMAKE_INSTALL_LIBDIR}/pkgconfig /)
set(osdg2_pc_libs)
foreach(library IN LISTS osdg2_libraries)
  list(PREPEND osdg2_pc_libs -l${library})
endforeach()
get_filename_component(osdg2_osd_libdir ${OpenSubdiv_CPU_LIBRARY} DIRECTORY)
if(NOT osdg2_osd_libdir IN_LIST CMAKE_CXX_IMPLICIT_LINK_DIRECTORIES)
  list(APPEND osdg2_pc_libs -L${osdg2_osd_libdir})
endif()
list(APPEND osdg2_pc_libs -losdCPU)
# The threaded evaluators: oneTBB and OpenMP (GCC's libgomp).
list(APPEND osdg2_pc_libs -ltbb ${OpenMP_CXX_FLAGS})
if(OSDG2_VULKAN AND CMAKE_DL_LIBS)
  list(APPEND osdg2_pc_libs -l${CMAKE_DL_LIBS})
endif()
list(APPEND osdg2_pc_libs -pthread)
if(OSDG2_SANITIZE)
  list(APPEND osdg2_pc_libs ${OSDG2_SANITIZE_FLAGS})
endif()
set(osdg2_pc_cflags -I\${includedir})
foreach(directory ${OpenSubdiv_INCLUDE_DIR} ${Vulkan_INCLUDE_DIR})
  if(NOT directory IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES)
    list(APPEND osdg2_pc_cflags -I${directory})
  endif()
endforeach()
list(JOIN osdg2_pc_libs " " OSDG2_PC_LIBS)
list(JOIN osdg2_pc_cflags " " OSDG2_PC_CFLAGS)
string(REGEX REPLACE "/$" "" osdg2_pc_prefix "${osdg2_pc_prefix}")
set(OSDG2_PC_PREFIX "\${pcfiledir}/${osdg2_pc_prefix}")
configure_file(cmake/osdg2.pc.in ${PROJECT_BINARY_DIR}/osdg2.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/osdg2.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
