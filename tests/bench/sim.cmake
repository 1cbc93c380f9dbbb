add_executable(convoy_sim_bench ${CMAKE_CURRENT_LIST_DIR}/sim_bench.cpp)
target_link_libraries(convoy_sim_bench PRIVATE convoy::launcher benchmark::benchmark_main)
convoy_strict_warnings(convoy_sim_bench)
