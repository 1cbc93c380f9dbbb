# convoy::dds tests: stop signals never interrupt a DDS thread (unit), the XML profiles load and carry the QoS they document (unit), every
# message type round-trips between two participants, transient-local assignments reach a late
# reader, MANUAL_BY_TOPIC liveliness reports exactly the silent agent, the stronger alive
# assignment writer owns a robot until its liveliness lapses (integration).
# Each test runs in its own process (gtest_discover_tests) on its own DDS domain (150..229,
# from the process id) with a hard timeout.
add_executable(convoy_dds_tests
  dds_host_local_test.cpp
  dds_liveliness_test.cpp
  dds_malformed_test.cpp
  dds_own_ports_test.cpp
  dds_ownership_test.cpp
  dds_partition_test.cpp
  dds_peers_test.cpp
  dds_profiles_test.cpp
  dds_roundtrip_test.cpp
  dds_transient_local_test.cpp
  stop_signals_test.cpp
)
target_link_libraries(convoy_dds_tests PRIVATE convoy::dds GTest::gtest_main Threads::Threads)
convoy_strict_warnings(convoy_dds_tests)

gtest_discover_tests(convoy_dds_tests
  TEST_FILTER "DdsProfiles*:DdsPeers*:DdsStopSignals*"
  PROPERTIES LABELS unit TIMEOUT 30
  DISCOVERY_TIMEOUT 30)
gtest_discover_tests(convoy_dds_tests
  TEST_FILTER "-DdsProfiles*:DdsPeers*:DdsStopSignals*"
  PROPERTIES LABELS integration TIMEOUT 60
  DISCOVERY_TIMEOUT 30)

# The same integration tests with Fast DDS intraprocess delivery off, so the two participants
# of the test process talk over the real SHM/UDP transports as separate processes would.
add_test(NAME DdsOverTransport.IntegrationTestsWithoutIntraprocessDelivery
  COMMAND convoy_dds_tests --gtest_filter=DdsHostLocal.*:DdsRoundTrip.*:DdsTransientLocal.*:DdsLiveliness.*:DdsOwnership.*:DdsPartition.*:DdsMalformed.*)
set_tests_properties(DdsOverTransport.IntegrationTestsWithoutIntraprocessDelivery PROPERTIES
  ENVIRONMENT "FASTRTPS_DEFAULT_PROFILES_FILE=${CMAKE_CURRENT_SOURCE_DIR}/no_intraprocess.xml"
  LABELS integration TIMEOUT 120)

add_executable(convoy_convert_tests convert_test.cpp)
target_link_libraries(convoy_convert_tests PRIVATE convoy::convert GTest::gtest_main)
convoy_strict_warnings(convoy_convert_tests)
gtest_discover_tests(convoy_convert_tests PROPERTIES LABELS unit)
