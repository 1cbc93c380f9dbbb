#pragma once
// convoy-driver: the motor-board driver of one robot, on the robot's computer. It takes the
// robot's wheel torques from DDS (convoy/torques, the robot's partition; its agent on the same
// host), turns each answer into a motor command on the board's serial device and reads the
// board's feedback, which it publishes with the device's state (convoy/driver_status, every
// status period and on every change).
//
//   - convoy-pwm/1 (PWM frames, Eq. 22) to one board, or ODrive ASCII in torque control to two
//     (wheels 1, 2 | wheel 3; idl/driver's odrive_link.hpp: armed and re-armed, torque set-points
//     and feedback requests on every command, the supply read every 500 ms).
//   - Watchdog: no torques for the robot file's torque_timeout_ms and the driver commands zero
//     (PwmHostLink); a command goes out at least every command period, so the board's own
//     timeout (100 ms) only fires when the driver itself is gone.
//   - A device that goes away (unplugged, a Bluetooth drop, a hang-up) is reported (log and
//     status: device_open false, with the errno text) and opened again every reopen period
//     until it is back, without a restart.
//   - On SIGINT/SIGTERM it commands zero before it closes the device.
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "convoy/scenario/robot_file.hpp"

namespace convoy::driver_app {

struct DriverAppConfig {
  scenario::RobotFile robot;         // its driver block is required
  std::vector<std::string> devices;  // empty: the robot file's devices (one per board)
  std::uint32_t domain_id = 0;
  std::string profiles_file;          // empty: dds::ResolveProfilesFile's default
  std::string participant_profile;    // empty: convoy_default
  std::string discovery_server;       // "host:port", or empty
  std::string keystore;               // empty: plain DDS
  bool host_local_user_data = false;  // --host-local (dds::ParticipantConfig)
  int status_period_ms = 100;
  int command_period_ms = 20;  // at least this often a command goes out
  int reopen_period_ms = 200;  // how often a missing device is tried again

  // Throws std::invalid_argument naming what is wrong (no driver block in the robot file, not
  // one device per board, a period that is not > 0).
  void Validate() const;
};

class DriverApp {
 public:
  explicit DriverApp(DriverAppConfig config);  // validates
  // Joins DDS and drives the board until *stop; returns 0, or 1 when DDS could not be set up
  // (the cause on stderr).
  int Run(const std::atomic<bool>& stop);

 private:
  DriverAppConfig config_;
};

}  // namespace convoy::driver_app
