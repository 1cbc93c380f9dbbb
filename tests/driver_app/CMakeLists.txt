# convoy-driver as a process on its own DDS domain, its board a simulated convoy-pwm/1 board
# (SimulatedPwmBoard) on a pseudo-terminal that the test serves: torques reach the wheels, the
# watchdog commands zero once torques stop, a device that goes away is reported and reopened
# when it returns, SIGTERM leaves the wheels commanded to zero. Integration: processes, DDS.
add_executable(convoy_driver_app_tests driver_process_test.cpp)
target_link_libraries(convoy_driver_app_tests PRIVATE
  convoy::driver_protocol convoy::dds GTest::gtest_main Threads::Threads convoy_test_child_process)
target_compile_definitions(convoy_driver_app_tests PRIVATE
  CONVOY_DRIVER_EXECUTABLE="$<TARGET_FILE:convoy-driver>")
add_dependencies(convoy_driver_app_tests convoy-driver)
convoy_strict_warnings(convoy_driver_app_tests)
gtest_discover_tests(convoy_driver_app_tests
  PROPERTIES LABELS integration TIMEOUT 60
  DISCOVERY_TIMEOUT 30)
