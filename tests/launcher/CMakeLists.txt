# convoy::launcher without processes (label unit): the fault schedule.
add_executable(convoy_launcher_tests
  fault_schedule_test.cpp
)
target_link_libraries(convoy_launcher_tests PRIVATE convoy::launcher CLI11::CLI11
  GTest::gtest_main)
target_compile_definitions(convoy_launcher_tests PRIVATE
  CONVOY_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/deploy/scenarios")
convoy_strict_warnings(convoy_launcher_tests)
gtest_discover_tests(convoy_launcher_tests PROPERTIES LABELS unit TIMEOUT 30
  DISCOVERY_TIMEOUT 30)
