find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
file(GLOB SEMISIMP_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/semisimp/*.cpp)
add_executable(semisimp ${SEMISIMP_CLI_SOURCES})
target_link_libraries(semisimp PRIVATE semisimp_authoring CLI11::CLI11 nlohmann_json::nlohmann_json semisimp_warnings)
install(TARGETS semisimp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The interactive editor (optional: built when GLFW, Dear ImGui and OpenGL are installed).
add_subdirectory(editor)
