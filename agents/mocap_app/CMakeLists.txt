# convoy::mocap_app: the motion-capture bridge process `convoy-mocap` (docs/mocap.md): its ROS 2
# input (geometry_msgs/PoseStamped over DDS, idl/ros2), its UDP socket and its convoy/pose
# writer around the pure core convoy::mocap (agents/mocap).
add_library(convoy_mocap_app
  src/mocap_app.cpp
  src/ros2_input.cpp
  src/udp_socket.cpp
)
add_library(convoy::mocap_app ALIAS convoy_mocap_app)
target_include_directories(convoy_mocap_app PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(convoy_mocap_app
  PUBLIC convoy::mocap convoy::scenario
  PRIVATE convoy::dds convoy::ros2_idl)
convoy_strict_warnings(convoy_mocap_app)

add_executable(convoy-mocap src/main.cpp)
target_link_libraries(convoy-mocap PRIVATE convoy::mocap_app convoy::scenario convoy::dds
  convoy::domain CLI11::CLI11)
convoy_strict_warnings(convoy-mocap)
install(TARGETS convoy-mocap RUNTIME DESTINATION bin)
