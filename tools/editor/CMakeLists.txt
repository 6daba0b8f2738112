# semisimp-editor: the interactive editor (GLFW, OpenGL 3.3 core, Dear ImGui), all from
# Debian packages (libglfw3-dev, libimgui-dev, libgl-dev). Optional: skipped with a message
# when those are missing, so the libraries and the CLI build on a machine without them.
find_package(glfw3 3.3 QUIET)
find_package(OpenGL QUIET)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(IMGUI QUIET IMPORTED_TARGET imgui)
endif()
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(glm REQUIRED)
find_path(SEMISIMP_STB_INCLUDE stb/stb_image_write.h)

if(NOT glfw3_FOUND OR NOT OpenGL_FOUND OR NOT IMGUI_FOUND OR NOT SEMISIMP_STB_INCLUDE)
  message(STATUS "semisimp-editor: not built (needs libglfw3-dev, libimgui-dev, libgl-dev, libstb-dev)")
  return()
endif()

file(GLOB SEMISIMP_EDITOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(semisimp-editor ${SEMISIMP_EDITOR_SOURCES})
target_include_directories(semisimp-editor PRIVATE ${SEMISIMP_STB_INCLUDE})
# Debian's libimgui.a carries the GLFW and OpenGL 3 backends (their headers in backends/).
target_link_libraries(semisimp-editor PRIVATE
  semisimp_authoring semisimp_runtime semisimp_format
  PkgConfig::IMGUI glfw OpenGL::GL ${CMAKE_DL_LIBS}
  glm::glm nlohmann_json::nlohmann_json CLI11::CLI11 semisimp_warnings)
install(TARGETS semisimp-editor RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
