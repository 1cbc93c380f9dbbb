// convoy-driver: one robot's motor-board driver (see convoy/driver_app/driver_app.hpp).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/driver_app/driver_app.hpp"
#include "convoy/driver_app/driver_command_line.hpp"
#include "convoy/scenario/robot_file.hpp"

int main(int argc, char** argv) {
  // First, before any DDS thread starts (they inherit its signal mask).
  const std::atomic<bool>& stop_requested = convoy::dds::StopOnSignals();
  using convoy::domain::ExitCode;
  CLI::App app{
      "convoy-driver: drives one robot's motor board from its agent's wheel torques.\n"
      "Reads the torques of the robot of --robot FILE (default /etc/convoy/robot.pbtxt; or of\n"
      "--robot-id in --scenario FILE, as a hardware-in-the-loop launch starts it) from DDS\n"
      "convoy/torques, maps them to PWM\n"
      "(the paper's Eq. 22, the robot file's coefficients) and writes convoy-pwm/1 frames to\n"
      "the board's serial device, or torque set-points to two ODrive boards (ASCII protocol);\n"
      "publishes the boards' feedback and the devices' state (convoy/driver_status). No\n"
      "torques for the torque timeout: it commands zero. A device that goes away is reported\n"
      "and opened again when it returns.\n"
      "Exit codes: 0 after SIGINT/SIGTERM, 1 DDS setup failed, 2 bad command line, robot file or "
      "scenario.",
      "convoy-driver"};
  convoy::driver_app::DriverCommandLine command_line;
  convoy::driver_app::DriverAppConfig config;
  convoy::driver_app::AddDriverCommandLine(app, command_line);
  app.add_option("--status-period-ms", config.status_period_ms,
                 "how often convoy/driver_status goes out")
      ->capture_default_str();
  app.add_option("--command-period-ms", config.command_period_ms,
                 "a command goes out at least this often (the board's timeout is 100 ms)")
      ->capture_default_str();
  app.add_option("--reopen-period-ms", config.reopen_period_ms,
                 "how often a missing device is tried again")
      ->capture_default_str();
  if (const std::optional<int> code = convoy::dds::ParseCommandLine(app, argc, argv)) return *code;
  try {
    if (!command_line.robot_file.empty()) {
      config.robot = convoy::scenario::LoadRobotFile(command_line.robot_file);
    } else if (!command_line.scenario_file.empty()) {
      const convoy::scenario::Scenario scenario =
          convoy::scenario::LoadScenario(command_line.scenario_file);
      if (std::none_of(scenario.robots.begin(), scenario.robots.end(),
                       [&](const auto& robot) { return robot.id == command_line.robot_id; })) {
        std::fprintf(stderr, "convoy-driver: --robot-id: %s has no robot %d\n",
                     command_line.scenario_file.c_str(), command_line.robot_id);
        return ExitCode::kBadInput;
      }
      config.robot = convoy::scenario::RobotFileFor(scenario, command_line.robot_id);
      config.robot.source_path = command_line.scenario_file;
    } else {  // neither: the package's place for the robot file
      command_line.robot_file = convoy::scenario::kInstalledRobotFile;
      config.robot = convoy::scenario::LoadRobotFile(command_line.robot_file);
    }
    config.devices = command_line.devices;
    const convoy::dds::DdsOptions& dds = command_line.dds;
    dds.Configure(config, config.robot.dds.domain_id, config.robot.dds.profile,
                  config.robot.security.keystore);
    if (config.discovery_server.empty() &&
        config.robot.dds.discovery == convoy::scenario::DdsConfig::Discovery::kServer) {
      config.discovery_server = config.robot.dds.discovery_server;
    }
    convoy::driver_app::DriverApp driver(config);
    return driver.Run(stop_requested);
  } catch (const convoy::scenario::ScenarioError& error) {
    std::fprintf(stderr, "convoy-driver: bad %s: %s\n",
                 command_line.robot_file.empty() ? "scenario" : "robot file", error.what());
    return ExitCode::kBadInput;
  } catch (const std::invalid_argument& error) {
    std::fprintf(stderr, "convoy-driver: %s\n", error.what());
    return ExitCode::kBadInput;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "convoy-driver: %s\n", error.what());
    return ExitCode::kRunFailed;
  }
}
