# convoy::supervisor_app: the supervisor process (SupervisorApp: DDS edge around the pure
# HealthMonitor and FormationPlan), the `convoy ctl` client functions, and the command line of
# the executable convoy-supervisor as `convoy launch` writes it (SupervisorCommandLine).
add_library(convoy_supervisor_app
  src/ctl.cpp
  src/health_monitor.cpp
  src/supervisor_app.cpp
  src/supervisor_command_line.cpp
  src/supervisor_roles.cpp
)
add_library(convoy::supervisor_app ALIAS convoy_supervisor_app)
target_include_directories(convoy_supervisor_app PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_supervisor_app
  PUBLIC convoy::supervisor convoy::scenario convoy::dds CLI11::CLI11
  PRIVATE convoy::convert)
convoy_strict_warnings(convoy_supervisor_app)

add_executable(convoy-supervisor src/supervisor_main.cpp)
target_link_libraries(convoy-supervisor PRIVATE convoy::supervisor_app CLI11::CLI11)
convoy_strict_warnings(convoy-supervisor)
install(TARGETS convoy-supervisor RUNTIME DESTINATION bin)

