# convoy::mocap (pure): quaternion to planar pose and tilt, the frame transform, the
# convoy-mocap/1 datagram parser (every malformed kind refused with its reason and counted), the
# core's validity, loss and ordering rules; and the mocap config file's loader (shipped example,
# rejections at file:line:col with the field).
add_executable(convoy_mocap_tests mocap_core_test.cpp mocap_file_test.cpp)
target_link_libraries(convoy_mocap_tests PRIVATE convoy::mocap convoy::scenario
  GTest::gtest_main)
target_include_directories(convoy_mocap_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../scenario)
cmake_path(SET convoy_mocap_robots_dir NORMALIZE "${CMAKE_CURRENT_SOURCE_DIR}/../../deploy/robots")
target_compile_definitions(convoy_mocap_tests PRIVATE
  CONVOY_ROBOTS_DIR="${convoy_mocap_robots_dir}")
convoy_strict_warnings(convoy_mocap_tests)
gtest_discover_tests(convoy_mocap_tests PROPERTIES LABELS unit)
