// convoy-agent: one robot's agent process (see convoy/agents/app/agent_app.hpp).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "convoy/agents/app/agent_app.hpp"
#include "convoy/agents/app/agent_command_line.hpp"
#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/scenario/robot_file.hpp"
#include "convoy/scenario/scenario.hpp"

int main(int argc, char** argv) {
  // First, before any DDS thread starts (they inherit its signal mask).
  const std::atomic<bool>& stop_requested = convoy::dds::StopOnSignals();
  using convoy::domain::ExitCode;
  convoy::agents::AgentAppConfig config;
  convoy::agents::AgentCommandLine command_line;
  CLI::App cli{
      "convoy-agent: the agent of one robot of a convoy (Ramirez-Neria et al. 2023).\n"
      "Reads its pose and its leader's (DDS topic convoy/pose), runs the robot's GPIO observer\n"
      "and ADRC / sliding-mode controller and answers every pose tick with wheel torques\n"
      "(convoy/torques). Its role (leader, follower, out), its leader and its references come\n"
      "only from the supervisor's assignment (convoy/assignment) at run time; its robot config\n"
      "file (--robot, default /etc/convoy/robot.pbtxt; or in a launch the scenario, --scenario\n"
      "and --robot-id) gives the robot's\n"
      "physical parameters, gains and DDS settings. If its own or its leader's pose is older\n"
      "than --stale-ms it brakes to standstill (MODE_SAFE_STOP in convoy/status); so it does,\n"
      "with status diverged and a run event `diverged`, if its error passes 1 m or its wheels\n"
      "stay saturated while its disturbance estimate grows (latched until a newer epoch).\n"
      "Exit codes: 0 after SIGINT/SIGTERM, 1 DDS setup failed, 2 bad command line, robot file\n"
      "or scenario.",
      "convoy-agent"};
  convoy::agents::AddAgentCommandLine(cli, command_line);
  cli.add_option("--stale-ms", config.stale_ms,
                 "Watchdog: an own or leader pose older than this (wall time) puts the agent "
                 "in safe stop")
      ->capture_default_str();
  cli.add_option("--leader-wait-ms", config.leader_wait_ms,
                 "How long a follower waits for its leader's pose of a tick before it uses the "
                 "leader's latest (fresh) pose, extrapolated to the tick (real-time plant: at "
                 "most a fifth of a step)")
      ->capture_default_str();
  cli.add_option("--pose-source", config.pose_source,
                 "Participant name of the pose source (the plant, or a motion-capture bridge); "
                 "default: the robot file's pose_source, else convoy-plant. Secured, an agent "
                 "assigned without a pose whose DDS Security handshake with it is stuck rejoins "
                 "the domain with a fresh participant (at most 3 times)");
  // Tests only: forces one rejoin (make before break) this long after the first assignment.
  cli.add_option("--test-rejoin-after-s", config.test_rejoin_after_s)
      ->check(CLI::NonNegativeNumber)
      ->group("");
  if (const std::optional<int> exit_code = convoy::dds::ParseCommandLine(cli, argc, argv)) {
    return *exit_code;
  }
  config.robot_file = command_line.robot_file;
  if (config.robot_file.empty() && command_line.scenario_file.empty()) {
    config.robot_file = convoy::scenario::kInstalledRobotFile;  // the package's place for it
  }
  config.robot_id = command_line.robot_id;
  config.scenario_file = command_line.scenario_file;
  if (command_line.dds.domain_id) config.domain_id = static_cast<int>(*command_line.dds.domain_id);
  config.profiles_file = command_line.dds.profiles_file;
  config.participant_profile = command_line.dds.participant_profile;
  config.discovery_server = command_line.dds.discovery_server;
  config.keystore = command_line.dds.keystore;
  config.host_local_user_data = command_line.dds.host_local;

  std::optional<convoy::agents::AgentApp> app;
  try {
    app.emplace(config);
  } catch (const convoy::scenario::ScenarioError& e) {
    std::fprintf(stderr, "convoy-agent: bad %s: %s\n",
                 config.robot_file.empty() ? "scenario" : "robot file", e.what());
    return ExitCode::kBadInput;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "convoy-agent: %s\n", e.what());
    return ExitCode::kBadInput;
  }
  app->WatchStopFlag(&stop_requested);
  return app->Run();
}
