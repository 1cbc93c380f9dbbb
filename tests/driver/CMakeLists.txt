# convoy::driver_protocol (unit): Eq. 22 and its inverse, convoy-pwm/1 frames (round trips and
# every corruption rejected and counted), ODrive ASCII commands and replies, both ends of each
# link.
add_executable(convoy_driver_tests
  odrive_ascii_test.cpp
  odrive_link_test.cpp
  pwm_frame_test.cpp
  pwm_link_test.cpp
  pwm_mapping_test.cpp
)
target_link_libraries(convoy_driver_tests PRIVATE convoy::driver_protocol GTest::gtest_main)
convoy_strict_warnings(convoy_driver_tests)
gtest_discover_tests(convoy_driver_tests
  PROPERTIES LABELS unit TIMEOUT 30
  DISCOVERY_TIMEOUT 30)
