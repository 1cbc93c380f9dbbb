# Benchmarks: built on demand, not registered with ctest (timings are not pass/fail).
# Each area may add its own benchmarks in tests/bench/<area>.cmake; they are included here.
add_executable(convoy_control_bench control_bench.cpp)
target_link_libraries(convoy_control_bench PRIVATE convoy::control convoy_test_allocation_counter benchmark::benchmark_main)
convoy_strict_warnings(convoy_control_bench)

foreach(area plant dds sim view)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${area}.cmake)
endforeach()
