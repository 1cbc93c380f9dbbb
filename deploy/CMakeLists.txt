# convoy::deploy: the `convoy` command line (sim, and later launch/ctl/report), run summaries,
# metrics; plus the launcher scripts, DDS profiles (dds/) and scenarios (scenarios/).
add_library(convoy_deploy
  src/launch.cpp
  src/metrics.cpp
  src/plant_setup.cpp
  src/record_sink.cpp
  src/run_summary.cpp
  src/simulation.cpp
)
add_library(convoy::deploy ALIAS convoy_deploy)
target_include_directories(convoy_deploy PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_deploy PUBLIC convoy::agents convoy::supervisor convoy::scenario convoy::record convoy::plant convoy::dds)
convoy_strict_warnings(convoy_deploy)

add_executable(convoy src/convoy_main.cpp)
target_link_libraries(convoy PRIVATE convoy::deploy convoy::supervisor_app CLI11::CLI11)
convoy_strict_warnings(convoy)
install(TARGETS convoy RUNTIME DESTINATION bin)
