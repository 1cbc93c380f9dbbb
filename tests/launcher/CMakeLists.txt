# convoy::launcher without processes (label unit): the launch plan of the deploy scenarios
# (which processes, with which command lines, discovery and profile decisions), the fault
# schedule, and every child's command line: ToArgs() parsed back by the registering function
# the child's main uses gives the same struct.
add_executable(convoy_launcher_tests
  command_line_test.cpp
  fault_schedule_test.cpp
  launch_plan_test.cpp
  netns_test.cpp
  shm_segments_test.cpp
  sweep_test.cpp
)
target_link_libraries(convoy_launcher_tests PRIVATE convoy::launcher CLI11::CLI11
  GTest::gmock GTest::gtest_main)
target_compile_definitions(convoy_launcher_tests PRIVATE
  CONVOY_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/deploy/scenarios")
convoy_strict_warnings(convoy_launcher_tests)
gtest_discover_tests(convoy_launcher_tests PROPERTIES LABELS unit TIMEOUT 30
  DISCOVERY_TIMEOUT 30)
