# convoy::deploy: the `convoy` command line (sim, launch, ctl, report), run summaries,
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
# `convoy report` runs the report script from the source tree with record_pb2.py from this build.
target_compile_definitions(convoy PRIVATE
  CONVOY_REPORT_SCRIPT="${CMAKE_SOURCE_DIR}/deploy/report/convoy_report.py"
  CONVOY_PYTHON_DIR="${CMAKE_BINARY_DIR}/python")
add_dependencies(convoy convoy_record_python)
install(TARGETS convoy RUNTIME DESTINATION bin)
add_subdirectory(record)
