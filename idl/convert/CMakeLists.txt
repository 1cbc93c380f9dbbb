# convoy::convert: every conversion between the wire messages (convoy.idl), the run record's
# messages (record.proto) and the domain structs (convoy::domain), validated on the way in.
add_library(convoy_convert src/record.cpp src/wire.cpp)
add_library(convoy::convert ALIAS convoy_convert)
target_include_directories(convoy_convert PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_convert PUBLIC convoy::idl convoy::record convoy::domain)
convoy_strict_warnings(convoy_convert)
