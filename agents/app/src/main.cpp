// convoy-agent: one robot's agent process (see convoy/agents/app/agent_app.hpp).
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "convoy/agents/app/agent_app.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/scenario/scenario.hpp"

int main(int argc, char** argv) {
  convoy::agents::AgentAppConfig config;
  CLI::App cli{
      "convoy-agent: the agent of one robot of a convoy (Ramirez-Neria et al. 2023).\n"
      "Reads its pose and its leader's (DDS topic convoy/pose), runs the robot's GPIO observer\n"
      "and ADRC / sliding-mode controller and answers every pose tick with wheel torques\n"
      "(convoy/torques). Its role (leader, follower, out), its leader and its references come\n"
      "only from the supervisor's assignment (convoy/assignment) at run time; the scenario file\n"
      "gives the robot's physical parameters and gains. If its own or its leader's pose is older\n"
      "than --stale-ms it brakes to standstill (MODE_SAFE_STOP in convoy/status).\n"
      "Exit codes: 0 after SIGINT/SIGTERM, 1 DDS setup failed, 2 bad command line or scenario.",
      "convoy-agent"};
  cli.add_option("--robot-id", config.robot_id, "This robot's id in the scenario")->required();
  cli.add_option("--scenario", config.scenario_file,
                 "Scenario file (protobuf text, e.g. deploy/scenarios/paper-sim.pbtxt): this "
                 "robot's model, controller type and gains, step size")
      ->required();
  cli.add_option("--domain", config.domain_id,
                 "DDS domain id (0..232); default: the scenario's dds.domain_id");
  cli.add_option("--profiles-file", config.profiles_file,
                 "Fast DDS XML QoS profiles; default: $CONVOY_DDS_PROFILES_FILE, else "
                 "deploy/dds/convoy_profiles.xml of the source tree, else the installed copy");
  cli.add_option("--participant-profile", config.participant_profile,
                 "Participant profile of the profiles file (convoy_default, convoy_udp_only, "
                 "convoy_discovery_client, ...); default: the scenario's dds.profile if set, "
                 "else convoy_default");
  cli.add_option("--stale-ms", config.stale_ms,
                 "Watchdog: an own or leader pose older than this (wall time) puts the agent "
                 "in safe stop")
      ->capture_default_str();
  cli.add_option("--leader-wait-ms", config.leader_wait_ms,
                 "Lockstep: how long a follower waits for its leader's pose of a tick before "
                 "it uses the leader's latest (fresh) pose")
      ->capture_default_str();
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = cli.exit(e);
    return code == 0 ? 0 : 2;
  }

  std::optional<convoy::agents::AgentApp> app;
  try {
    app.emplace(config);
  } catch (const convoy::scenario::ScenarioError& e) {
    std::fprintf(stderr, "convoy-agent: bad scenario: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "convoy-agent: %s\n", e.what());
    return 2;
  }
  app->WatchStopFlag(&convoy::dds::StopOnSignals());
  return app->Run();
}
