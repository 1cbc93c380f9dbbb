# convoy::recorder: the recorder process of `convoy launch` (RecorderApp: its own DDS
# participant, subscribing to poses, wheel torques, assignments, run events and plant status,
# writing DIR/run.record with convoy::record's RecordWriter); the executable convoy-record and its
# command line as `convoy launch` writes it (RecorderCommandLine).
add_library(convoy_recorder src/recorder_app.cpp src/recorder_command_line.cpp)
add_library(convoy::recorder ALIAS convoy_recorder)
target_include_directories(convoy_recorder PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_recorder
  PUBLIC convoy::record convoy::scenario convoy::dds
  PRIVATE convoy::run convoy::convert CLI11::CLI11)
convoy_strict_warnings(convoy_recorder)

add_executable(convoy-record src/record_main.cpp)
target_link_libraries(convoy-record PRIVATE convoy::recorder CLI11::CLI11)
convoy_strict_warnings(convoy-record)
install(TARGETS convoy-record RUNTIME DESTINATION bin)
