find_package(GTest REQUIRED)
find_package(nlohmann_json REQUIRED)
include(GoogleTest)

set(SEMISIMP_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
# glTF-Validator is an npm library; tests/tools/validate_gltf.mjs wraps it (scripts/setup.sh installs it).
set(SEMISIMP_GLTF_VALIDATOR_DIR ${PROJECT_SOURCE_DIR}/.tools/node_modules/gltf-validator)

# One test executable per library (tests/<lib>/*.cpp), plus end-to-end CLI tests.
foreach(suite format runtime authoring cli)
  file(GLOB suite_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/*.cpp)
  if(NOT suite_sources)
    continue()
  endif()
  # The format suite stays independent of authoring (it tests the container alone).
  if(suite STREQUAL "format")
    add_executable(semisimp_${suite}_tests ${suite_sources})
  else()
    add_executable(semisimp_${suite}_tests ${suite_sources} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp)
    target_include_directories(semisimp_${suite}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
  endif()
  target_compile_definitions(semisimp_${suite}_tests PRIVATE
    SEMISIMP_TEST_DATA_DIR="${SEMISIMP_TEST_DATA_DIR}"
    SEMISIMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    SEMISIMP_GLTF_VALIDATOR_DIR="${SEMISIMP_GLTF_VALIDATOR_DIR}")
  target_link_libraries(semisimp_${suite}_tests PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json semisimp_warnings)
  if(suite STREQUAL "format")
    target_link_libraries(semisimp_${suite}_tests PRIVATE semisimp_format)
  elseif(suite STREQUAL "runtime")
    target_link_libraries(semisimp_${suite}_tests PRIVATE semisimp_runtime semisimp_authoring)
  else()
    target_link_libraries(semisimp_${suite}_tests PRIVATE semisimp_authoring)
  endif()
  if(suite STREQUAL "cli" AND TARGET semisimp)
    add_dependencies(semisimp_${suite}_tests semisimp)
    target_compile_definitions(semisimp_${suite}_tests PRIVATE SEMISIMP_CLI="$<TARGET_FILE:semisimp>")
  endif()
  gtest_discover_tests(semisimp_${suite}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The C API compiled as C99 (tests/c/c_api_smoke.c): the header must be valid C and the
# runtime must link into a C program. Its input is built by the CLI (a test fixture).
if(TARGET semisimp)
  add_executable(semisimp_c_api_smoke ${CMAKE_CURRENT_SOURCE_DIR}/c/c_api_smoke.c)
  set_target_properties(semisimp_c_api_smoke PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_link_libraries(semisimp_c_api_smoke PRIVATE semisimp_runtime)
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(semisimp_c_api_smoke PRIVATE -Wall -Wextra -pedantic $<$<BOOL:${SEMISIMP_WERROR}>:-Werror>)
  endif()
  set(c_api_model ${CMAKE_CURRENT_BINARY_DIR}/c_api_cow.lodh)
  add_test(NAME c_api_build_model COMMAND semisimp build ${SEMISIMP_TEST_DATA_DIR}/cow.obj -o ${c_api_model})
  set_tests_properties(c_api_build_model PROPERTIES FIXTURES_SETUP c_api_model)
  add_test(NAME c_api_smoke COMMAND semisimp_c_api_smoke ${c_api_model})
  set_tests_properties(c_api_smoke PROPERTIES FIXTURES_REQUIRED c_api_model)
endif()

# The editor's headless test (tests/editor/CMakeLists.txt: only when the editor is built and xvfb-run exists).
add_subdirectory(editor)
