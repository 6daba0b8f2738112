find_package(glm REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
file(GLOB SEMISIMP_AUTHORING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(semisimp_authoring ${SEMISIMP_AUTHORING_SOURCES})
add_library(semisimp::authoring ALIAS semisimp_authoring)
set_target_properties(semisimp_authoring PROPERTIES EXPORT_NAME authoring OUTPUT_NAME semisimp_authoring)
target_include_directories(semisimp_authoring PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(semisimp_authoring
  PUBLIC semisimp_format semisimp_runtime
  PRIVATE $<BUILD_INTERFACE:glm::glm> TinyGLTF::TinyGLTF $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>
          TBB::tbb embree $<BUILD_INTERFACE:semisimp_warnings>)
install(TARGETS semisimp_authoring EXPORT semisimpTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
