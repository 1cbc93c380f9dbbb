# convoy::driver_app: the motor-board driver process `convoy-driver` (one robot's torques from
# DDS to its board's serial device, the board's feedback back to DDS) and its serial-device edge.
# The protocols themselves are pure, in idl/driver (convoy::driver_protocol),
# shared with the plant's simulated boards.
add_library(convoy_driver_app
  src/driver_app.cpp
  src/driver_command_line.cpp
  src/serial_port.cpp
)
add_library(convoy::driver_app ALIAS convoy_driver_app)
target_include_directories(convoy_driver_app PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(convoy_driver_app
  PUBLIC convoy::scenario
  PUBLIC convoy::dds
  PRIVATE convoy::driver_protocol CLI11::CLI11)
convoy_strict_warnings(convoy_driver_app)

add_executable(convoy-driver src/main.cpp)
target_link_libraries(convoy-driver PRIVATE convoy::driver_app convoy::scenario convoy::dds
  convoy::domain CLI11::CLI11)
convoy_strict_warnings(convoy-driver)
install(TARGETS convoy-driver RUNTIME DESTINATION bin)
