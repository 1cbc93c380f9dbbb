# Multi-process integration tests of `convoy launch` (label integration). Each launch gets a DDS
# domain of its own from the launcher's host-wide lock, and a hard timeout here.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(convoy_launch_tests
  paper_converges_as_processes
  lockstep_launch_matches_sim
  agents_start_in_waves_once_the_previous_ones_are_assigned
  convoy10_converges
  convoy10_loss_rechains_and_reinserts
  deadline_keeps_lockstep_going_while_an_agent_is_stopped
  unscripted_agent_death_fails_the_launch
  bad_scenario_is_rejected_before_anything_starts
  bad_command_lines_exit_two_with_a_message
  no_record_launch_runs_without_a_recorder
  interrupt_stops_everything_cleanly
  hil_converges_within_twice_the_direct_path
  hil_killed_driver_is_restarted_and_its_robot_recovers
)
foreach(name IN LISTS convoy_launch_tests)
  add_test(NAME Launch.${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/launch_tests.py
            ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}/deploy/scenarios ${name})
  # Serial: launches of a dozen processes each would compete for the 2 cores (and a lockstep
  # deadline missed under that load would spoil the determinism check); the interrupt test
  # also inspects /dev/shm, which concurrent runs would populate.
  set_tests_properties(Launch.${name} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()

# convoy sweep (label integration): grids of real sims in child processes, the emitted job file
# collected after the runs, and bad sweeps refused before anything runs.
foreach(name IN ITEMS
    sweep_runs_the_grid_and_each_run_is_the_sim_of_its_values
    emitted_jobs_run_elsewhere_and_are_collected
    bad_sweeps_are_refused_before_anything_runs)
  add_test(NAME SweepCommand.${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_tests.py
            ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}/deploy/scenarios ${name})
  # Serial: two sims at a time take both cores.
  set_tests_properties(SweepCommand.${name} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()

# The live view (label integration): a @foxglove/ws-protocol client (npm, tests/js) watching a
# launch, the built-in page in headless Chromium (its screenshot in BUILD/test-output/), bad
# view options. Serial: each runs a launch.
foreach(name IN ITEMS
    foxglove_client_sees_the_run
    bad_view_options_are_refused
    built_in_page_shows_the_robots)
  add_test(NAME View.${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/view_tests.py
            ${CMAKE_BINARY_DIR}/bin ${CMAKE_SOURCE_DIR}/deploy/scenarios ${CONVOY_JS_DIR}
            ${CMAKE_BINARY_DIR}/test-output ${name})
  set_tests_properties(View.${name} PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE)
endforeach()
