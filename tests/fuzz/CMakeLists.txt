# libFuzzer targets for the inputs that come from outside (README.md here): the scenario loader
# (fuzz_scenario), the run-record reader (fuzz_record) and every DDS sample validator
# (fuzz_dds_samples). Two modes:
#   - the main (GCC) build: ctest entries, label fuzz, that run run_fuzz.sh. It configures and
#     builds the clang tree BUILD/fuzz (CONVOY_FUZZ=ON), fuzzes each target for a bounded time,
#     then runs its kept crash reproducers (regressions/<target>/). A crash, a sanitizer report,
#     a leak, a timeout or an out-of-memory fails the test.
#   - CONVOY_FUZZ=ON (that clang tree): the fuzz executables themselves.
set(convoy_fuzz_targets fuzz_scenario fuzz_record fuzz_dds_samples)

if(CONVOY_FUZZ)
  # The project's libraries are built with -fsanitize=fuzzer-no-link,address,undefined (the
  # top-level CONVOY_FUZZ block); a harness links libFuzzer's main too.
  function(convoy_fuzz_executable target)
    add_executable(${target} ${target}.cpp)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
    target_link_libraries(${target} PRIVATE ${ARGN})
    convoy_strict_warnings(${target})
  endfunction()

  convoy_fuzz_executable(fuzz_scenario convoy::scenario convoy::control)
  convoy_fuzz_executable(fuzz_record convoy::record convoy::convert convoy::domain)
  convoy_fuzz_executable(fuzz_dds_samples
    convoy::idl convoy::convert convoy::agent_app convoy::agents convoy::scenario
    convoy::supervisor_app)
  target_compile_definitions(fuzz_dds_samples PRIVATE
    CONVOY_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")

  # Build time: the process libraries are linked for a few small parts (AgentLoop; HealthMonitor,
  # DetailValue, PlanFromScenario) and are mostly DDS and command-line code that no input
  # reaches; -O0 halves their compile time. The control law AgentLoop calls (convoy::agents,
  # convoy::control) keeps -O1.
  foreach(library convoy_dds convoy_agent_app convoy_supervisor_app)
    target_compile_options(${library} PRIVATE -O0)
  endforeach()

  # Not a fuzz target: writes the seed corpus of fuzz_dds_samples (`run_fuzz.sh seeds`).
  add_executable(fuzz_dds_seed_writer dds_seed_writer.cpp)
  target_link_libraries(fuzz_dds_seed_writer PRIVATE convoy::idl convoy::convert convoy::scenario)
  target_compile_definitions(fuzz_dds_seed_writer PRIVATE
    CONVOY_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")
  convoy_strict_warnings(fuzz_dds_seed_writer)
  return()
endif()

# The main build: build the clang tree once (a fixture), then one test per target. Each target
# fuzzes CONVOY_FUZZ_SECONDS (environment, default 45) and runs its regressions; the TIMEOUTs
# (1460 s in all) are the hard bounds of a CI run (for longer runs call run_fuzz.sh directly, see
# README.md).
set(convoy_fuzz_script ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh)
add_test(NAME Fuzz.build_clang_tree
  COMMAND ${convoy_fuzz_script} --build-dir ${CMAKE_BINARY_DIR} build)
set_tests_properties(Fuzz.build_clang_tree PROPERTIES
  LABELS fuzz TIMEOUT 900 RUN_SERIAL TRUE FIXTURES_SETUP convoy_fuzz_tree)
foreach(target IN LISTS convoy_fuzz_targets)
  add_test(NAME Fuzz.${target}
    COMMAND ${convoy_fuzz_script} --build-dir ${CMAKE_BINARY_DIR} run ${target})
  set_tests_properties(Fuzz.${target} PROPERTIES
    LABELS fuzz TIMEOUT 140 RUN_SERIAL TRUE FIXTURES_REQUIRED convoy_fuzz_tree)
endforeach()
