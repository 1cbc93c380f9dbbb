add_executable(convoy_sim_tests simulation_test.cpp)
target_link_libraries(convoy_sim_tests PRIVATE convoy::launcher GTest::gtest_main)
target_compile_definitions(convoy_sim_tests PRIVATE
  CONVOY_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/deploy/scenarios")
convoy_strict_warnings(convoy_sim_tests)
gtest_discover_tests(convoy_sim_tests PROPERTIES LABELS property TIMEOUT 120)
