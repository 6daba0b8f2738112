# A tiny engine-side project: it finds the installed semisimp package and links the
# runtime alone, proving that an engine needs neither the authoring library nor our sources.
cmake_minimum_required(VERSION 3.22)
project(semisimp_consumer CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(semisimp 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE semisimp::runtime)
