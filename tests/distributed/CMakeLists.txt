# Distributed integration tests (label distributed): `convoy launch --hosts netns`, each host of
# the scenario in its own network namespace, with network faults (partition, packet loss, host
# down) and supervisor faults. Root only; serial (each run is 6-12 processes in real time on 2
# cores); each launch gets its own DDS domain and a hard timeout.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(convoy_distributed_tests
  distributed10_converges
  partition_brakes_rechains_and_rejoins
  loss10_loses_no_robot_and_stays_within_twice_the_clean_run
  loss30_holds_or_brakes_and_reports
  base_station_cut_off_every_agent_brakes_then_resumes
  supervisor_stall_declares_nobody_lost
  supervisor_dies_and_the_standby_takes_over
  robot_host_down_is_rechained_and_rejoins
  lockstep_partition_stops_waiting_and_recovers
  secured_hosts_find_each_other_by_initial_peers
  interrupt_and_sigkill_leave_no_namespace
)
foreach(name IN LISTS convoy_distributed_tests)
  add_test(NAME Distributed.${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/distributed_tests.py
            ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}/deploy/scenarios ${name})
  # The partition test runs its scenario five times.
  # Skipped (exit 77) when not run as root.
  set_tests_properties(Distributed.${name} PROPERTIES LABELS distributed TIMEOUT 900
    RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
endforeach()
