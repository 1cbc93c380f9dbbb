#include "convoy/driver_app/driver_command_line.hpp"

#include <CLI/CLI.hpp>

namespace convoy::driver_app {

std::vector<std::string> DriverCommandLine::ToArgs() const {
  std::vector<std::string> args;
  if (!robot_file.empty()) args.insert(args.end(), {"--robot", robot_file});
  if (robot_id != 0) args.insert(args.end(), {"--robot-id", std::to_string(robot_id)});
  if (!scenario_file.empty()) args.insert(args.end(), {"--scenario", scenario_file});
  for (const std::string& device : devices) args.insert(args.end(), {"--device", device});
  dds.AppendArgs(args);
  return args;
}

// The files are checked by their loaders, whose errors name the file and the errno text.
void AddDriverCommandLine(CLI::App& app, DriverCommandLine& command_line) {
  CLI::Option* robot =
      app.add_option("--robot", command_line.robot_file,
                     "Robot config file (protobuf text, e.g. /etc/convoy/robot.pbtxt): its "
                     "driver block says the protocol, the devices and the mapping");
  CLI::Option* scenario =
      app.add_option("--scenario", command_line.scenario_file,
                     "Instead of --robot: a scenario whose robot --robot-id has a driver block "
                     "(hardware in the loop, as convoy launch starts it), with --device")
          ->excludes(robot);
  app.add_option("--robot-id", command_line.robot_id, "The robot's id in the scenario")
      ->needs(scenario);
  robot->excludes(scenario);
  app.add_option("--device", command_line.devices,
                 "Serial device, once per board (PWM frames: one; ODrive: two, wheels 1 and 2 "
                 "| wheel 3), instead of the robot file's (e.g. /dev/ttyUSB0)");
  dds::AddDdsOptions(app, command_line.dds);
}

}  // namespace convoy::driver_app
