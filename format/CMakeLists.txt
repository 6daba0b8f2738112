file(GLOB SEMISIMP_FORMAT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(semisimp_format ${SEMISIMP_FORMAT_SOURCES})
add_library(semisimp::format ALIAS semisimp_format)
set_target_properties(semisimp_format PROPERTIES EXPORT_NAME format OUTPUT_NAME semisimp_format)
target_include_directories(semisimp_format PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(semisimp_format PRIVATE $<BUILD_INTERFACE:semisimp_warnings>)
install(TARGETS semisimp_format EXPORT semisimpTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
