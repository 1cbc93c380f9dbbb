# convoy-mocap as a process on its own DDS domain: a test publisher with exactly ROS 2's names
# and encoding (rt/<topic>, geometry_msgs::msg::dds_::PoseStamped_, XCDR1) and a loopback
# convoy-mocap/1 datagram give convoy poses to the robots' readers, exact to 1e-9; a tilted body
# gives valid false; unknown bodies and malformed datagrams publish nothing and are counted.
# Integration: processes, DDS, a hard timeout.
add_executable(convoy_mocap_app_tests mocap_process_test.cpp)
target_link_libraries(convoy_mocap_app_tests PRIVATE
  convoy::mocap convoy::dds convoy::ros2_idl GTest::gtest_main Threads::Threads
  convoy_test_child_process)
target_compile_definitions(convoy_mocap_app_tests PRIVATE
  CONVOY_MOCAP_EXECUTABLE="$<TARGET_FILE:convoy-mocap>")
add_dependencies(convoy_mocap_app_tests convoy-mocap)
convoy_strict_warnings(convoy_mocap_app_tests)
gtest_discover_tests(convoy_mocap_app_tests
  PROPERTIES LABELS integration TIMEOUT 60
  DISCOVERY_TIMEOUT 30)
