# convoy::supervisor_app tests: HealthMonitor bookkeeping (unit); SupervisorApp with 10 fake
# agents on DDS, and the convoy ctl client against it (integration: own DDS domain from the
# process id, hard timeout).
set(convoy_supervisor_app_tests_dir ${PROJECT_SOURCE_DIR}/tests/supervisor_app)
add_executable(convoy_supervisor_app_tests
  ${convoy_supervisor_app_tests_dir}/ctl_test.cpp
  ${convoy_supervisor_app_tests_dir}/health_monitor_network_test.cpp
  ${convoy_supervisor_app_tests_dir}/health_monitor_test.cpp
  ${convoy_supervisor_app_tests_dir}/supervisor_app_test.cpp
  ${convoy_supervisor_app_tests_dir}/supervisor_network_test.cpp
)
target_link_libraries(convoy_supervisor_app_tests PRIVATE
  convoy::supervisor_app convoy::convert GTest::gtest_main Threads::Threads)
target_compile_definitions(convoy_supervisor_app_tests PRIVATE
  CONVOY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The DDS tests' helpers (participant config, WaitUntil) and the supervisor tests' chain.
target_include_directories(convoy_supervisor_app_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/dds
                           ${PROJECT_SOURCE_DIR}/tests/supervisor)
convoy_strict_warnings(convoy_supervisor_app_tests)

gtest_discover_tests(convoy_supervisor_app_tests
  TEST_FILTER "HealthMonitor*"
  PROPERTIES LABELS unit TIMEOUT 30
  DISCOVERY_TIMEOUT 30)
gtest_discover_tests(convoy_supervisor_app_tests
  TEST_FILTER "-HealthMonitor*"
  PROPERTIES LABELS integration TIMEOUT 120
  DISCOVERY_TIMEOUT 30)

# The executable tests spawn convoy-supervisor.
add_dependencies(convoy_supervisor_app_tests convoy-supervisor)
target_compile_definitions(convoy_supervisor_app_tests PRIVATE
  CONVOY_SUPERVISOR_BINARY="$<TARGET_FILE:convoy-supervisor>")

# The same integration tests with Fast DDS intraprocess delivery off, so the supervisor, the
# fake agents and ctl of the test process talk over the real SHM/UDP transports.
add_test(NAME SupervisorAppOverTransport.IntegrationTestsWithoutIntraprocessDelivery
  COMMAND convoy_supervisor_app_tests --gtest_filter=SupervisorApp.*:CtlTest.*:SupervisorNetwork.*)
set_tests_properties(SupervisorAppOverTransport.IntegrationTestsWithoutIntraprocessDelivery
  PROPERTIES
  ENVIRONMENT "FASTRTPS_DEFAULT_PROFILES_FILE=${PROJECT_SOURCE_DIR}/tests/dds/no_intraprocess.xml"
  LABELS integration TIMEOUT 120)
