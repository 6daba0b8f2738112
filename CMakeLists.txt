cmake_minimum_required(VERSION 3.22)
project(semisimp VERSION 0.1.0 LANGUAGES C CXX)

# Release unless the caller asks otherwise: the tool and its benchmarks are judged by speed.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SEMISIMP_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(SEMISIMP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(SEMISIMP_BUILD_BENCH "Build the Google Benchmark suites" ON)
option(SEMISIMP_BUILD_TOOLS "Build the semisimp command-line tool" ON)

# Warnings for our own targets only (never for the packages we include).
add_library(semisimp_warnings INTERFACE)
target_compile_options(semisimp_warnings INTERFACE -Wall -Wextra -Wno-missing-field-initializers)
if(SEMISIMP_WERROR)
  target_compile_options(semisimp_warnings INTERFACE -Werror)
endif()

include(GNUInstallDirs)

add_subdirectory(format)
add_subdirectory(runtime)
add_subdirectory(authoring)
if(SEMISIMP_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(SEMISIMP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SEMISIMP_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ---- install + package config: find_package(semisimp) gives semisimp::format,
# semisimp::runtime and semisimp::authoring.
include(CMakePackageConfigHelpers)
install(EXPORT semisimpTargets NAMESPACE semisimp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/semisimp)
configure_package_config_file(cmake/semisimpConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/semisimpConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/semisimp)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/semisimpConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/semisimpConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/semisimpConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/semisimp)
