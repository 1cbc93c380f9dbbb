# Plant benchmarks (included by tests/bench/CMakeLists.txt when present): robot-steps per second
# of BulletPlant and ModelPlant for N = 1 .. 1000 robots. Not a ctest test.
add_executable(convoy_plant_bench ${CMAKE_CURRENT_LIST_DIR}/plant_bench.cpp)
target_link_libraries(convoy_plant_bench PRIVATE convoy::physics benchmark::benchmark_main)
convoy_strict_warnings(convoy_plant_bench)
