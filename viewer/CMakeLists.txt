# osdg2-viewer: GLFW + Vulkan graphics (linked against libvulkan), Dear ImGui
# panel, headless screenshots. The Vulkan compute tessellation (osdg2_vk, its
# own compute context) feeds it, the CPU one (osdg2_far) as the fallback.
find_package(Vulkan REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSDG2_VIEWER_DEPS REQUIRED IMPORTED_TARGET glfw3 imgui)
find_program(OSDG2_VIEWER_GLSLANG glslangValidator REQUIRED)

# Shaders to SPIR-V at build time, embedded as uint32_t arrays.
set(spirv_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(spirv_headers)
foreach(stage vert frag)
  set(header ${spirv_dir}/surface_${stage}.spv.h)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${spirv_dir}
    COMMAND ${OSDG2_VIEWER_GLSLANG} -V --target-env vulkan1.1 -I${CMAKE_CURRENT_SOURCE_DIR}/shaders
            --vn osdg2_viewer_surface_${stage} -o ${header} ${CMAKE_CURRENT_SOURCE_DIR}/shaders/surface.${stage}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/surface.${stage} ${CMAKE_CURRENT_SOURCE_DIR}/shaders/push_constants.glsl
    COMMENT "glslangValidator surface.${stage}"
    VERBATIM)
  list(APPEND spirv_headers ${header})
endforeach()

add_executable(osdg2-viewer main.cpp scene.cpp renderer.cpp window.cpp ${spirv_headers})
target_compile_definitions(osdg2-viewer PRIVATE OSDG2_SHAPES_DIR="${OSDG2_SHAPES_DIR}")
target_include_directories(osdg2-viewer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${spirv_dir})
target_link_libraries(osdg2-viewer PRIVATE osdg2_vk osdg2_far Vulkan::Vulkan PkgConfig::OSDG2_VIEWER_DEPS)
# `VkFooInfo info{VK_STRUCTURE_TYPE_FOO_INFO};` (sType set, the rest zero) is
# the Vulkan idiom; -Wextra would flag every one.
target_compile_options(osdg2-viewer PRIVATE -Wno-missing-field-initializers)
