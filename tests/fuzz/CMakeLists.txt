# The .lodh decoder fuzzer: libFuzzer + AddressSanitizer + UndefinedBehaviorSanitizer
# (clang only). Works as a subdirectory (option SEMISIMP_FUZZ in format/CMakeLists.txt) or
# standalone, which is what scripts/fuzz.sh does:
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ && cmake --build build-fuzz
cmake_minimum_required(VERSION 3.22)
if(NOT DEFINED PROJECT_NAME)
  project(semisimp_fuzz CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo)
  endif()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzzer needs clang (libFuzzer): use -DCMAKE_CXX_COMPILER=clang++")
endif()

set(SEMISIMP_FORMAT_DIR ${CMAKE_CURRENT_LIST_DIR}/../../format)
find_package(zstd REQUIRED)
if(TARGET zstd::libzstd_shared)
  set(fuzz_zstd zstd::libzstd_shared)
else()
  set(fuzz_zstd zstd::libzstd_static)
endif()

# The format library again, instrumented for coverage and the sanitizers.
file(GLOB fuzz_format_sources CONFIGURE_DEPENDS ${SEMISIMP_FORMAT_DIR}/src/*.cpp)
set(fuzz_sanitize -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(semisimp_format_fuzz STATIC ${fuzz_format_sources})
target_include_directories(semisimp_format_fuzz PUBLIC ${SEMISIMP_FORMAT_DIR}/include)
target_compile_options(semisimp_format_fuzz PRIVATE -fsanitize=fuzzer-no-link ${fuzz_sanitize})
target_link_libraries(semisimp_format_fuzz PRIVATE ${fuzz_zstd})

add_executable(semisimp_fuzz_decode ${CMAKE_CURRENT_LIST_DIR}/fuzz_decode.cpp)
target_compile_options(semisimp_fuzz_decode PRIVATE -fsanitize=fuzzer ${fuzz_sanitize})
target_link_options(semisimp_fuzz_decode PRIVATE -fsanitize=fuzzer ${fuzz_sanitize})
target_link_libraries(semisimp_fuzz_decode PRIVATE semisimp_format_fuzz ${fuzz_zstd})

# A short run over the golden files and seeds/ (sections no golden has) as a test (the full bounded run is scripts/fuzz.sh).
# libFuzzer writes what it finds into the first corpus directory: a scratch one in the
# build tree, never the golden directory, which is only read.
if(BUILD_TESTING OR SEMISIMP_BUILD_TESTS)
  enable_testing()
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/corpus)
  add_test(NAME fuzz_decode_smoke
           COMMAND semisimp_fuzz_decode -max_total_time=20 -rss_limit_mb=2048 -timeout=10
                   -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/
                   ${CMAKE_CURRENT_BINARY_DIR}/corpus ${CMAKE_CURRENT_LIST_DIR}/../format/golden
                   ${CMAKE_CURRENT_LIST_DIR}/seeds)
endif()
