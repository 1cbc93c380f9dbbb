add_executable(convoy_view_bench ${CMAKE_CURRENT_LIST_DIR}/view_bench.cpp)
target_link_libraries(convoy_view_bench PRIVATE convoy::view convoy::run benchmark::benchmark_main)
convoy_strict_warnings(convoy_view_bench)
