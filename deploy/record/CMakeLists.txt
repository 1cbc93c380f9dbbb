# convoy::record_app: the recorder process of `convoy launch` (RecorderApp: its own DDS
# participant, subscribing to poses, wheel torques, assignments, run events and plant status,
# writing DIR/run.record with convoy::record's RecordWriter); the executable convoy-record.
add_library(convoy_record_app src/recorder_app.cpp)
add_library(convoy::record_app ALIAS convoy_record_app)
target_include_directories(convoy_record_app PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_record_app
  PUBLIC convoy::record convoy::scenario convoy::dds
  PRIVATE convoy::deploy)
convoy_strict_warnings(convoy_record_app)

add_executable(convoy-record src/record_main.cpp)
target_link_libraries(convoy-record PRIVATE convoy::record_app CLI11::CLI11)
convoy_strict_warnings(convoy-record)
install(TARGETS convoy-record RUNTIME DESTINATION bin)
