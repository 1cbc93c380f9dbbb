# convoy::scenario: schema, loader validation, the shipped scenario and robot files.
add_executable(convoy_scenario_tests
  scenario_rejection_test.cpp
  scenario_files_test.cpp
  scenario_model_test.cpp
  scenario_allocation_test.cpp
  overrides_test.cpp
  robot_file_test.cpp)
target_link_libraries(convoy_scenario_tests PRIVATE convoy::scenario convoy_test_allocation_counter GTest::gtest_main)
cmake_path(SET convoy_scenario_dir NORMALIZE "${CMAKE_CURRENT_SOURCE_DIR}/../../deploy/scenarios")
cmake_path(SET convoy_robots_dir NORMALIZE "${CMAKE_CURRENT_SOURCE_DIR}/../../deploy/robots")
target_compile_definitions(convoy_scenario_tests PRIVATE
  CONVOY_SCENARIO_DIR="${convoy_scenario_dir}"
  CONVOY_ROBOTS_DIR="${convoy_robots_dir}")
convoy_strict_warnings(convoy_scenario_tests)
gtest_discover_tests(convoy_scenario_tests PROPERTIES LABELS unit)
