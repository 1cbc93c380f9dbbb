# convoy::dds_convert: wire messages <-> plain structs (agents, control), validated.
add_library(convoy_dds_convert src/convert.cpp)
add_library(convoy::dds_convert ALIAS convoy_dds_convert)
target_include_directories(convoy_dds_convert PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_dds_convert PUBLIC convoy::idl convoy::agents)
convoy_strict_warnings(convoy_dds_convert)
