# convoy-agent tests. Unit: the per-tick decision logic (AgentLoop) without DDS. Integration:
# the convoy-agent executable on its own DDS domain (150 + pid % 80) against a test that plays
# supervisor and plant.

add_executable(convoy_agent_app_tests
  agent_loop_test.cpp
  agent_loop_loss_test.cpp
  agent_process_test.cpp
  divergence_watchdog_test.cpp
  loss_property_test.cpp
)
target_link_libraries(convoy_agent_app_tests PRIVATE
  convoy::agent_app convoy::dds convoy::convert convoy::run convoy::physics GTest::gtest_main Threads::Threads
  convoy_test_child_process)
target_compile_definitions(convoy_agent_app_tests PRIVATE
  CONVOY_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios"
  CONVOY_AGENT_EXECUTABLE="$<TARGET_FILE:convoy-agent>")
add_dependencies(convoy_agent_app_tests convoy-agent)
convoy_strict_warnings(convoy_agent_app_tests)

gtest_discover_tests(convoy_agent_app_tests
  TEST_FILTER "AgentLoop*:DivergenceWatchdog*-AgentLoopUnderLoss*:AgentLoopDivergence*"
  PROPERTIES LABELS unit TIMEOUT 30
  DISCOVERY_TIMEOUT 30)
# Whole convoys of AgentLoops on a plant (lossy_convoy.hpp): seconds each.
gtest_discover_tests(convoy_agent_app_tests
  TEST_FILTER "AgentLoopUnderLoss*:AgentLoopDivergence*:*AgentLoopCleanScenario*"
  PROPERTIES LABELS property TIMEOUT 300
  DISCOVERY_TIMEOUT 30)
gtest_discover_tests(convoy_agent_app_tests
  TEST_FILTER "AgentProcess*"
  PROPERTIES LABELS integration TIMEOUT 120
  DISCOVERY_TIMEOUT 30)
