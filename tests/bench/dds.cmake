# DDS benchmarks, included by tests/bench/CMakeLists.txt when this file exists.
# convoy_dds_roundtrip: header-only round-trip measurement (dds_roundtrip.hpp) for the raw
# ping-pong baseline and the later convoy-loop bench. convoy_dds_pingpong: the baseline
# (not a ctest test): `convoy_dds_pingpong [--round-trips 5000] [--profile convoy_udp_only]`.
add_library(convoy_dds_roundtrip INTERFACE)
target_include_directories(convoy_dds_roundtrip INTERFACE ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(convoy_dds_roundtrip INTERFACE convoy::dds Threads::Threads)

add_executable(convoy_dds_pingpong ${CMAKE_CURRENT_LIST_DIR}/dds_pingpong.cpp)
target_link_libraries(convoy_dds_pingpong PRIVATE convoy_dds_roundtrip CLI11::CLI11)
convoy_strict_warnings(convoy_dds_pingpong)
