#pragma once
// The command line `convoy launch` gives convoy-driver, as a struct: the launcher writes it
// with ToArgs(), the driver's main reads it with AddDriverCommandLine(), so the two cannot drift
// (a round-trip test holds them together). The periods are the main's own options.
//
// On a robot computer: --robot FILE (its driver block names the devices). In a launch with
// hardware in the loop: --scenario FILE --robot-id N (the robot's driver block, RobotFileFor)
// and one --device per board, the plant's simulated boards.
#include <string>
#include <vector>

#include "convoy/dds/dds_options.hpp"

namespace CLI {
class App;
}  // namespace CLI

namespace convoy::driver_app {

struct DriverCommandLine {
  std::string robot_file;            // --robot
  int robot_id = 0;                  // --robot-id, with --scenario
  std::string scenario_file;         // --scenario
  std::vector<std::string> devices;  // --device, once per board: instead of the file's
  dds::DdsOptions dds;

  std::vector<std::string> ToArgs() const;
  bool operator==(const DriverCommandLine&) const = default;
};

// Registers --robot, --scenario, --robot-id, --device and the DDS options.
void AddDriverCommandLine(CLI::App& app, DriverCommandLine& command_line);

}  // namespace convoy::driver_app
