# convoy::launcher: the `convoy` command line: `sim` (a scenario in one process), `launch` (a
# scenario as processes), `ctl` and `report`. A launch is a pure plan (launch_plan: which
# processes with which typed command lines), a process group (process_group: spawn, reap, stop)
# and a pure fault schedule (fault_schedule), put together by the run loop (launch_run,
# launch_events).
add_library(convoy_launcher
  src/discovery_server.cpp
  src/fault_schedule.cpp
  src/launch.cpp
  src/launch_events.cpp
  src/launch_plan.cpp
  src/launch_run.cpp
  src/netns.cpp
  src/process_group.cpp
  src/shm_segments.cpp
  src/simulation.cpp
  src/sweep.cpp
)
add_library(convoy::launcher ALIAS convoy_launcher)
target_include_directories(convoy_launcher PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# The children's command lines (AgentCommandLine, ...) live with their programs.
target_link_libraries(convoy_launcher PUBLIC convoy::run convoy::agents convoy::supervisor
  convoy::dds convoy::agent_app convoy::driver_app convoy::plant_app convoy::supervisor_app
  convoy::recorder)
convoy_strict_warnings(convoy_launcher)

add_executable(convoy src/convoy_main.cpp)
target_link_libraries(convoy PRIVATE convoy::launcher convoy::supervisor_app CLI11::CLI11)
convoy_strict_warnings(convoy)
# `convoy report` runs the report script from the source tree with record_pb2.py from this build.
target_compile_definitions(convoy PRIVATE
  CONVOY_REPORT_SCRIPT="${CMAKE_SOURCE_DIR}/report/run_report.py"
  CONVOY_SECURITY_SCRIPT="${CMAKE_SOURCE_DIR}/security/convoy_security.py"
  CONVOY_SWEEP_SCRIPT="${CMAKE_SOURCE_DIR}/report/sweep_report.py"
  CONVOY_PYTHON_DIR="${CMAKE_BINARY_DIR}/python")
add_dependencies(convoy convoy_record_python convoy_scenario_python)
install(TARGETS convoy RUNTIME DESTINATION bin)
