# The editor's headless test: semisimp-editor's automation mode under Xvfb with Mesa's
# software OpenGL, driven by a script, its screenshots checked. Registered when the editor
# is built and xvfb-run is installed (scripts/setup.sh installs both; CI runs it).
find_program(SEMISIMP_XVFB_RUN xvfb-run)
if(NOT TARGET semisimp-editor OR NOT SEMISIMP_XVFB_RUN)
  if(DEFINED ENV{CI})  # CI installs both (scripts/setup.sh): a missing test there is an error, not a skip
    message(FATAL_ERROR "semisimp_editor_tests: CI is set but the editor or xvfb-run is missing")
  endif()
  message(STATUS "semisimp_editor_tests: not built (needs the semisimp-editor target and xvfb-run)")
  return()
endif()
find_path(SEMISIMP_STB_IMAGE_INCLUDE stb/stb_image.h REQUIRED)
find_package(glm REQUIRED)
# The action layer (no window) is compiled in as well: actions_test.cpp drives it directly.
add_executable(semisimp_editor_tests ${CMAKE_CURRENT_SOURCE_DIR}/editor_test.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/actions_test.cpp
  ${PROJECT_SOURCE_DIR}/tools/editor/actions.cpp ${PROJECT_SOURCE_DIR}/tools/editor/model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/../support/test_support.cpp)
target_include_directories(semisimp_editor_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support
  ${PROJECT_SOURCE_DIR}/tools/editor ${SEMISIMP_STB_IMAGE_INCLUDE})
target_compile_definitions(semisimp_editor_tests PRIVATE
  SEMISIMP_TEST_DATA_DIR="${SEMISIMP_TEST_DATA_DIR}"
  SEMISIMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SEMISIMP_EDITOR="$<TARGET_FILE:semisimp-editor>"
  SEMISIMP_XVFB_RUN="${SEMISIMP_XVFB_RUN}")
target_link_libraries(semisimp_editor_tests PRIVATE semisimp_authoring semisimp_runtime semisimp_format glm::glm
  GTest::gtest_main nlohmann_json::nlohmann_json semisimp_warnings)
add_dependencies(semisimp_editor_tests semisimp-editor)
# One ctest entry for the whole program: its cases share one editor run (SetUpTestSuite), and
# the runs stay sequential, since xvfb-run -a can race for a display number when started in
# parallel.
add_test(NAME semisimp_editor COMMAND semisimp_editor_tests)
set_tests_properties(semisimp_editor PROPERTIES TIMEOUT 120)
