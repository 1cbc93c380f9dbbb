# Packaging tests (label packaging; ServiceNotify.*: label unit): ServiceNotifier against a real
# AF_UNIX datagram socket; convoy-agent, convoy-driver, convoy-supervisor and `convoy discovery`
# (which also serves a client agent) send READY=1 and WATCHDOG=1 on $NOTIFY_SOCKET and stop
# sending WATCHDOG while stopped (SIGSTOP); the systemd units pass
# `systemd-analyze verify` and rate below 4.0 in `systemd-analyze security`; a downstream CMake
# project builds against `cmake --install` (find_package(convoy), convoy::control); and, only
# with CI=true or CONVOY_PACKAGE_TEST=1 (it installs into the real system, as root), the Debian
# package is built, checked by lintian, installed, run and purged.
find_package(Python3 REQUIRED COMPONENTS Interpreter)

add_executable(convoy_service_notify_tests service_notify_test.cpp)
target_link_libraries(convoy_service_notify_tests PRIVATE convoy::dds GTest::gtest_main)
convoy_strict_warnings(convoy_service_notify_tests)
gtest_discover_tests(convoy_service_notify_tests PROPERTIES LABELS unit TIMEOUT 30
  DISCOVERY_TIMEOUT 30)

foreach(process convoy-agent convoy-driver convoy-supervisor convoy-discovery)
  add_test(NAME Packaging.${process}_notifies_ready_and_watchdog
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/notify_process_test.py
            ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR} ${process})
  set_tests_properties(Packaging.${process}_notifies_ready_and_watchdog PROPERTIES
    LABELS "integration;packaging" TIMEOUT 90)
endforeach()

add_test(NAME Packaging.systemd_units_verify_and_rate_below_4
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/systemd_units_test.sh ${CMAKE_SOURCE_DIR}/deploy/systemd)
set_tests_properties(Packaging.systemd_units_verify_and_rate_below_4 PROPERTIES
  LABELS "unit;packaging" TIMEOUT 120)

add_test(NAME Packaging.cmake_consumer_links_installed_convoy_control
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/consumer)
set_tests_properties(Packaging.cmake_consumer_links_installed_convoy_control PROPERTIES
  LABELS "integration;packaging" TIMEOUT 300)

# Installs into the real system: skipped (77) unless CI=true or CONVOY_PACKAGE_TEST=1, and root.
add_test(NAME Packaging.debian_package_installs_runs_and_purges
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(Packaging.debian_package_installs_runs_and_purges PROPERTIES
  LABELS "integration;packaging" TIMEOUT 420 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
