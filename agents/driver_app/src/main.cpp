// convoy-driver: one robot's motor-board driver (see convoy/driver_app/driver_app.hpp).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/driver_app/driver_app.hpp"
#include "convoy/scenario/robot_file.hpp"

int main(int argc, char** argv) {
  using convoy::domain::ExitCode;
  CLI::App app{
      "convoy-driver: drives one robot's motor board from its agent's wheel torques.\n"
      "Reads the torques of the robot of --robot FILE (DDS convoy/torques), maps them to PWM\n"
      "(the paper's Eq. 22, the robot file's coefficients) and writes convoy-pwm/1 frames to\n"
      "the board's serial device; publishes the board's feedback and the device's state\n"
      "(convoy/driver_status). No torques for the torque timeout: it commands zero. A device\n"
      "that goes away is reported and opened again when it returns. ODrive boards: not yet.\n"
      "Exit codes: 0 after SIGINT/SIGTERM, 1 DDS setup failed, 2 bad command line or robot file.",
      "convoy-driver"};
  std::string robot_file;
  convoy::dds::DdsOptions dds;
  convoy::driver_app::DriverAppConfig config;
  app.add_option("--robot", robot_file, "robot config file (e.g. /etc/convoy/robot.pbtxt)")
      ->required();
  app.add_option("--device", config.device,
                 "serial device instead of the robot file's (e.g. /dev/ttyUSB0)");
  app.add_option("--status-period-ms", config.status_period_ms,
                 "how often convoy/driver_status goes out")
      ->capture_default_str();
  app.add_option("--command-period-ms", config.command_period_ms,
                 "a command goes out at least this often (the board's timeout is 100 ms)")
      ->capture_default_str();
  app.add_option("--reopen-period-ms", config.reopen_period_ms,
                 "how often a missing device is tried again")
      ->capture_default_str();
  convoy::dds::AddDdsOptions(app, dds);
  if (const std::optional<int> code = convoy::dds::ParseCommandLine(app, argc, argv)) return *code;
  try {
    config.robot = convoy::scenario::LoadRobotFile(robot_file);
    dds.Configure(config, config.robot.dds.domain_id, config.robot.dds.profile,
                  config.robot.security.keystore);
    if (config.discovery_server.empty() &&
        config.robot.dds.discovery == convoy::scenario::DdsConfig::Discovery::kServer) {
      config.discovery_server = config.robot.dds.discovery_server;
    }
    convoy::driver_app::DriverApp driver(config);
    return driver.Run(convoy::dds::StopOnSignals());
  } catch (const convoy::scenario::ScenarioError& error) {
    std::fprintf(stderr, "convoy-driver: bad robot file: %s\n", error.what());
    return ExitCode::kBadInput;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "convoy-driver: %s\n", error.what());
    return ExitCode::kBadInput;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "convoy-driver: %s\n", error.what());
    return ExitCode::kRunFailed;
  }
}
