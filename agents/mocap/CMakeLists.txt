# convoy::mocap: the pure core of convoy-mocap (agents/mocap_app): a quaternion to a planar
# pose with the tilt check, the frame transform, the convoy-mocap/1 UDP datagram parser, the
# body-to-robot map with the validity rules, frame counters and latency figures. No DDS, no
# sockets, no clock (times come in as arguments).
add_library(convoy_mocap
  src/planar.cpp
  src/udp_datagram.cpp
  src/mocap_core.cpp
)
add_library(convoy::mocap ALIAS convoy_mocap)
target_include_directories(convoy_mocap PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(convoy_mocap PUBLIC convoy::control)
target_compile_features(convoy_mocap PUBLIC cxx_std_20)
convoy_strict_warnings(convoy_mocap)
