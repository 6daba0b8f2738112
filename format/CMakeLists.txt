file(GLOB SEMISIMP_FORMAT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(semisimp_format ${SEMISIMP_FORMAT_SOURCES})
add_library(semisimp::format ALIAS semisimp_format)
set_target_properties(semisimp_format PROPERTIES EXPORT_NAME format OUTPUT_NAME semisimp_format)
target_include_directories(semisimp_format PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# zstd is the format's only dependency. In the build tree it is the imported target; an
# installed (static) semisimp_format asks its consumers' linker for -lzstd, so the installed
# package needs no find_dependency for it (libzstd-dev puts libzstd in the default path).
find_package(zstd REQUIRED)
if(TARGET zstd::libzstd_shared)
  set(SEMISIMP_ZSTD_TARGET zstd::libzstd_shared)
else()
  set(SEMISIMP_ZSTD_TARGET zstd::libzstd_static)
endif()
target_link_libraries(semisimp_format
  PRIVATE $<BUILD_INTERFACE:semisimp_warnings> $<BUILD_INTERFACE:${SEMISIMP_ZSTD_TARGET}>
  INTERFACE $<INSTALL_INTERFACE:zstd>)
install(TARGETS semisimp_format EXPORT semisimpTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# libFuzzer target for the decoders (tests/fuzz; clang only). scripts/fuzz.sh builds and runs it.
option(SEMISIMP_FUZZ "Build the .lodh decoder fuzzer (needs clang)" OFF)
if(SEMISIMP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SEMISIMP_FUZZ needs clang (libFuzzer); configure with CMAKE_CXX_COMPILER=clang++")
  endif()
  if(SEMISIMP_BUILD_TESTS)
    enable_testing()  # here too: the root enables testing only after this directory
  endif()
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/fuzz ${CMAKE_CURRENT_BINARY_DIR}/fuzz)
endif()
