# convoy::run: what a run is, for `convoy sim`, convoy-plant and convoy-record alike: one
# account of a run (RunAccount: the performance indices and events, fed tick by tick) with its
# sinks (ticks.csv, the run record, the progress line), summary.json and its table, and the
# plant of a scenario.
add_library(convoy_run
  src/metrics.cpp
  src/output_file.cpp
  src/plant_setup.cpp
  src/record_sink.cpp
  src/run_account.cpp
  src/run_summary.cpp
  src/tick_csv.cpp
)
add_library(convoy::run ALIAS convoy_run)
target_include_directories(convoy_run PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(convoy_run PUBLIC convoy::domain convoy::convert convoy::scenario convoy::record convoy::physics)
convoy_strict_warnings(convoy_run)
