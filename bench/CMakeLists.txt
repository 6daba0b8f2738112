find_package(benchmark REQUIRED)
find_package(meshoptimizer REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)
# Each bench/bench_*.cpp is one Google Benchmark executable; peers are measured in the same run.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
file(GLOB bench_support CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
# The support code (meshes, peers, allocation counter) is compiled once, as an object library
# (linked directly, so every object goes into every executable: the allocation counter
# replaces operator new).
add_library(semisimp_bench_support OBJECT ${bench_support})
target_include_directories(semisimp_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(semisimp_bench_support PUBLIC SEMISIMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(semisimp_bench_support PUBLIC semisimp_authoring semisimp_runtime benchmark::benchmark
  meshoptimizer::meshoptimizer OpenMeshCore OpenMeshTools glm::glm nlohmann_json::nlohmann_json
  PRIVATE semisimp_warnings)
foreach(src ${bench_sources})
  get_filename_component(name ${src} NAME_WE)
  add_executable(semisimp_${name} ${src})
  target_link_libraries(semisimp_${name} PRIVATE semisimp_bench_support semisimp_warnings)
endforeach()
