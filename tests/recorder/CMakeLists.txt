# convoy-record in `convoy launch` (label integration, serial: each launch starts ~5 processes
# on a shared 2-core host): the paper run recorded completely (6000 ticks of both robots, zero
# gaps, J(tau) from the record = the plant's summary.json within 1e-9 relative, clean end); a
# SIGKILLed recorder is reported, the launch still finishes (exit 0), and the partial record
# reads cleanly up to its last whole entry.
add_executable(convoy_recorder_tests recorder_app_test.cpp)
target_link_libraries(convoy_recorder_tests PRIVATE
  convoy::recorder convoy::record convoy::run GTest::gtest_main)
target_compile_definitions(convoy_recorder_tests PRIVATE
  CONVOY_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  CONVOY_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/deploy/scenarios")
convoy_strict_warnings(convoy_recorder_tests)
add_dependencies(convoy_recorder_tests convoy convoy-record convoy-plant convoy-agent
  convoy-supervisor)
gtest_discover_tests(convoy_recorder_tests
  PROPERTIES LABELS integration TIMEOUT 180 RUN_SERIAL TRUE
  DISCOVERY_TIMEOUT 30)

# convoy-record on a full disk (its record a symlink to /dev/full): the cause on stderr and as an
# io_error run event, exit 1. One process, its own DDS domain.
add_executable(convoy_recorder_io_tests recorder_io_test.cpp)
target_link_libraries(convoy_recorder_io_tests PRIVATE
  convoy::dds convoy::convert convoy::domain GTest::gtest_main Threads::Threads)
target_compile_definitions(convoy_recorder_io_tests PRIVATE
  CONVOY_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  CONVOY_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/deploy/scenarios")
convoy_strict_warnings(convoy_recorder_io_tests)
add_dependencies(convoy_recorder_io_tests convoy-record)
gtest_discover_tests(convoy_recorder_io_tests
  PROPERTIES LABELS integration TIMEOUT 60
  DISCOVERY_TIMEOUT 30)

# convoy-record (in process, its own DDS domain) against forged samples: torques of ticks the
# plant has not published and a plant status beyond the run are refused and counted, and the
# genuine ticks are recorded without the forgeries' gaps. And rejoining mid-run with a fresh
# participant (as after a stuck secured handshake): no tick lost, no event written twice.
add_executable(convoy_recorder_hostile_tests recorder_hostile_test.cpp recorder_rejoin_test.cpp)
target_link_libraries(convoy_recorder_hostile_tests PRIVATE
  convoy::recorder convoy::scenario convoy::dds GTest::gtest_main Threads::Threads)
target_compile_definitions(convoy_recorder_hostile_tests PRIVATE
  CONVOY_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/deploy/scenarios")
convoy_strict_warnings(convoy_recorder_hostile_tests)
gtest_discover_tests(convoy_recorder_hostile_tests
  PROPERTIES LABELS integration TIMEOUT 60
  DISCOVERY_TIMEOUT 30)
