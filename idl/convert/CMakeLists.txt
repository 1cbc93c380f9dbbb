# convoy::convert: wire messages (convoy.idl) <-> domain structs, validated on the way in.
add_library(convoy_convert src/wire.cpp)
add_library(convoy::convert ALIAS convoy_convert)
target_include_directories(convoy_convert PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_convert PUBLIC convoy::idl convoy::domain)
convoy_strict_warnings(convoy_convert)
