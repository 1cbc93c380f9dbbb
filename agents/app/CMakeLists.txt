# convoy::agent_app: the agent process `convoy-agent` (one robot's AgentLoop behind the thin DDS
# edge), its pure per-tick decision logic (AgentLoop, testable without DDS) and its command line
# as `convoy launch` writes it (AgentCommandLine).
add_library(convoy_agent_app
  src/agent_app.cpp
  src/agent_command_line.cpp
  src/agent_loop.cpp
  src/agent_loop_config.cpp
  src/agent_loop_loss.cpp
  src/divergence_watchdog.cpp
)
add_library(convoy::agent_app ALIAS convoy_agent_app)
target_include_directories(convoy_agent_app PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(convoy_agent_app
  PUBLIC convoy::agents convoy::scenario convoy::dds
  PRIVATE convoy::convert CLI11::CLI11 spdlog::spdlog Threads::Threads)
convoy_strict_warnings(convoy_agent_app)

add_executable(convoy-agent src/main.cpp)
target_link_libraries(convoy-agent PRIVATE convoy::agent_app convoy::scenario convoy::dds CLI11::CLI11
  spdlog::spdlog)
convoy_strict_warnings(convoy-agent)
install(TARGETS convoy-agent RUNTIME DESTINATION bin)

