# convoy::agents: the agent's pure core (role, observer, controller) and the agent process.
add_library(convoy_agents
  src/agent_core.cpp
)
add_library(convoy::agents ALIAS convoy_agents)
target_include_directories(convoy_agents PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(convoy_agents PUBLIC convoy::control convoy::domain)
convoy_strict_warnings(convoy_agents)
add_subdirectory(app)
add_subdirectory(driver_app)
add_subdirectory(mocap)
add_subdirectory(mocap_app)
