# convoy-plant tests: the LockstepScheduler (unit, no DDS) and PlantApp on DDS against agents
# played by the test with convoy::agents::AgentCore (integration: own DDS domain, hard timeout).
add_executable(convoy_plant_app_tests
  lockstep_scheduler_test.cpp
  plant_app_test.cpp
  plant_faults_test.cpp
  plant_process_faults_test.cpp
  realtime_pacer_test.cpp
  ros2_mirror_test.cpp
  simulated_boards_test.cpp
)
target_link_libraries(convoy_plant_app_tests PRIVATE
  convoy::plant_app convoy::dds convoy::convert convoy::launcher convoy::driver_protocol
  convoy::ros2_idl GTest::gtest_main
  Threads::Threads)
target_compile_definitions(convoy_plant_app_tests PRIVATE
  CONVOY_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios"
  CONVOY_PLANT_EXE="$<TARGET_FILE:convoy-plant>")
add_dependencies(convoy_plant_app_tests convoy-plant)
convoy_strict_warnings(convoy_plant_app_tests)
gtest_discover_tests(convoy_plant_app_tests
  TEST_FILTER "LockstepScheduler*:RecordingFromMessage*:RealtimePacer*:RunOutputFile*:SimulatedBoards*"
  PROPERTIES LABELS unit TIMEOUT 30
  DISCOVERY_TIMEOUT 30)
gtest_discover_tests(convoy_plant_app_tests
  TEST_FILTER "PlantApp*:PlantRos2Mirror*"
  PROPERTIES LABELS integration TIMEOUT 120
  DISCOVERY_TIMEOUT 30)
