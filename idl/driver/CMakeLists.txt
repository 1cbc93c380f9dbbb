# convoy::driver_protocol: what convoy-driver and the simulated motor boards say on a serial
# line, without the line: the paper's Eq. 22 torque <-> PWM mapping, the convoy-pwm/1 binary
# frames (CRC-16, resynchronising decoder) and ODrive's ASCII protocol (torque control). Pure:
# no DDS, no I/O, no clock (docs/driver-protocols.md).
add_library(convoy_driver_protocol
  src/odrive_ascii.cpp
  src/odrive_link.cpp
  src/pwm_frame.cpp
  src/pwm_link.cpp
  src/pwm_mapping.cpp
)
add_library(convoy::driver_protocol ALIAS convoy_driver_protocol)
target_include_directories(convoy_driver_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
convoy_strict_warnings(convoy_driver_protocol)
