# Unit and property tests of convoy::control (the paper's mathematics).
add_executable(convoy_control_tests
  allocation_test.cpp
  angles_test.cpp
  closed_loop_test.cpp
  controller_test.cpp
  formation_test.cpp
  gap_test.cpp
  gpio_test.cpp
  input_map_test.cpp
  omni_model_test.cpp
  trajectory_test.cpp
)
target_link_libraries(convoy_control_tests PRIVATE convoy::control convoy_test_allocation_counter GTest::gmock GTest::gtest_main)
convoy_strict_warnings(convoy_control_tests)
gtest_discover_tests(convoy_control_tests PROPERTIES LABELS unit)
