#include "convoy/launcher/launch_plan.hpp"

#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "convoy/dds/topics.hpp"
#include "convoy/domain/dds_address.hpp"
#include "convoy/launcher/fault_schedule.hpp"
#include "convoy/plant_app/simulated_boards.hpp"

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;

bool UsesDiscoveryServer(const scenario::Scenario& scenario, const LaunchOptions& options) {
  if (options.discovery != "auto") return options.discovery == "server";
  switch (scenario.dds.discovery) {
    case scenario::DdsConfig::Discovery::kSimple:
      return false;
    case scenario::DdsConfig::Discovery::kServer:
      return true;
    case scenario::DdsConfig::Discovery::kAuto:
      break;
  }
  // Secured convoys use SIMPLE discovery: Fast DDS 2.9.1 cannot secure a discovery server
  // (LaunchOptions::keystore; launch.cpp refuses an explicit server).
  if (!options.keystore.empty()) return false;
  return static_cast<int>(scenario.robots.size()) > kDiscoveryServerAboveRobots;
}

// Sets the plan's discovery server: the scenario's if it names one (started here if local),
// else one of the launch's own.
void PlanDiscoveryServer(const scenario::Scenario& scenario, LaunchPlan& plan,
                         DiscoveryServerCommandLine& server) {
  plan.discovery_server = true;
  server.port = kDiscoveryServerBasePort + static_cast<int>(plan.domain_id);
  plan.start_discovery_server = true;
  if (scenario.dds.discovery_server_given) {
    const std::optional<domain::HostPort> given =
        domain::ParseHostPort(scenario.dds.discovery_server);
    if (!given) {
      throw std::invalid_argument("dds.discovery_server: expected \"host:port\", got \"" +
                                  scenario.dds.discovery_server + "\"");
    }
    server.port = given->port;
    plan.start_discovery_server = given->host == "127.0.0.1" || given->host == "localhost";
    if (!plan.start_discovery_server) {
      plan.dds.discovery_server = scenario.dds.discovery_server;
      return;
    }
  }
  plan.dds.discovery_server = server.listen_address + ":" + std::to_string(server.port);
}

// Secured across hosts: no discovery server (Fast DDS 2.9.1 cannot secure one) but SIMPLE
// discovery announced by unicast to every host, UDP only, through a profiles file of the launch.
void PlanInitialPeers(const LaunchPaths& paths, const HostNetwork& network, LaunchPlan& plan) {
  plan.initial_peers = network.peer_addresses;
  plan.source_profiles_file = paths.profiles_file;
  plan.dds.profiles_file = (paths.absolute_out_dir / "logs" / "dds_profiles.xml").string();
  plan.dds.participant_profile = dds::kInitialPeersParticipantProfile;
}

}  // namespace

std::vector<std::string> PlannedProcess::Argv() const {
  std::vector<std::string> argv{executable.string()};
  const std::vector<std::string> args =
      std::visit([](const auto& options) { return options.ToArgs(); }, command_line);
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

std::string InitialPeersProfiles(const std::string& source_xml,
                                 const std::vector<std::string>& peers) {
  const std::size_t end = source_xml.rfind("</profiles>");
  if (end == std::string::npos) {
    throw std::invalid_argument("the DDS profiles file has no </profiles>: cannot add " +
                                std::string(dds::kInitialPeersParticipantProfile));
  }
  std::ostringstream profile;
  profile << "    <!-- Written by convoy launch: a secured launch across hosts. -->\n"
          << "    <participant profile_name=\"" << dds::kInitialPeersParticipantProfile << "\">\n"
          << "      <rtps>\n        <name>convoy</name>\n        <builtin>\n"
          << "          <discovery_config>\n"
          << "            <discoveryProtocol>SIMPLE</discoveryProtocol>\n"
          << "          </discovery_config>\n          <initialPeersList>\n";
  for (const std::string& peer : peers) {
    profile << "            <locator><udpv4><address>" << peer << "</address></udpv4></locator>\n";
  }
  profile << "          </initialPeersList>\n          <mutation_tries>400</mutation_tries>\n"
          << "        </builtin>\n        <userTransports>\n"
          << "          <transport_id>convoy_udpv4</transport_id>\n        </userTransports>\n"
          << "        <useBuiltinTransports>false</useBuiltinTransports>\n      </rtps>\n"
          << "    </participant>\n  ";
  return source_xml.substr(0, end) + profile.str() + source_xml.substr(end);
}

LaunchPlan MakeLaunchPlan(const scenario::Scenario& scenario, const LaunchOptions& options,
                          const LaunchPaths& paths, std::uint32_t domain_id,
                          const HostNetwork& network) {
  using Mode = HostNetwork::Mode;
  const int robots = static_cast<int>(scenario.robots.size());
  LaunchPlan plan;
  plan.domain_id = domain_id;
  plan.logs_dir = paths.out_dir / "logs";
  plan.dds.domain_id = domain_id;
  plan.dds.profiles_file = paths.profiles_file;
  DiscoveryServerCommandLine server;
  const scenario::HostConfig* base = scenario.BaseStation();
  if (network.mode != Mode::kOneHost && !options.keystore.empty()) {
    PlanInitialPeers(paths, network, plan);
  } else if (network.mode == Mode::kNetns) {
    // The launch's own server on the base station; UDP only between the namespaces.
    plan.discovery_server = true;
    plan.start_discovery_server = true;
    server.listen_address = network.base_address;
    server.port = kDiscoveryServerBasePort;
    plan.dds.discovery_server = server.listen_address + ":" + std::to_string(server.port);
    plan.dds.participant_profile = dds::kDiscoveryClientUdpOnlyParticipantProfile;
  } else if (network.mode == Mode::kOneOfMany) {
    plan.discovery_server = true;
    const bool here = base != nullptr && base->name == network.only_host;
    if (scenario.dds.discovery_server_given) {
      plan.dds.discovery_server = scenario.dds.discovery_server;
      const std::optional<domain::HostPort> given =
          domain::ParseHostPort(scenario.dds.discovery_server);
      if (!given) {
        throw std::invalid_argument("dds.discovery_server: expected \"host:port\", got \"" +
                                    scenario.dds.discovery_server + "\"");
      }
      server.listen_address = given->host;
      server.port = given->port;
    } else {
      if (network.base_address.empty()) {
        throw std::invalid_argument(
            "the base station \"" + (base ? base->name : std::string("?")) +
            "\" has no address: the other hosts cannot find its discovery server (set the "
            "base station's host.address or dds.discovery_server in the scenario)");
      }
      server.listen_address = network.base_address;
      server.port = kDiscoveryServerBasePort;
      plan.dds.discovery_server = server.listen_address + ":" + std::to_string(server.port);
    }
    plan.start_discovery_server = here;
    plan.dds.participant_profile = !scenario.dds.profile.empty()
                                       ? scenario.dds.profile
                                       : dds::kDiscoveryClientParticipantProfile;
  } else {
    if (UsesDiscoveryServer(scenario, options)) PlanDiscoveryServer(scenario, plan, server);
    plan.dds.participant_profile = !scenario.dds.profile.empty() ? scenario.dds.profile
                                   : plan.discovery_server ? dds::kDiscoveryClientParticipantProfile
                                                           : dds::kDefaultParticipantProfile;
    // Every process on this host: user data by shared memory only (dds::ParticipantConfig::
    // host_local_user_data), which doubled the lockstep ticks/s (N = 4: 2872 -> 5578, N = 32:
    // 215 -> 423). Not with a profile of the scenario's (it may have no shared memory), not
    // secured (untried), not with ROS 2 mirrors (a ROS 2 node of another DDS vendor reads them
    // by UDP).
    plan.dds.host_local = scenario.dds.profile.empty() && options.keystore.empty() &&
                          scenario.security.keystore.empty() && !scenario.dds.ros2_names;
  }
  if (!options.keystore.empty()) plan.dds.keystore = fs::absolute(options.keystore).string();
  plan.record = options.record;
  plan.record_file = paths.absolute_out_dir / "run.record";
  plan.recorder_ready_file = paths.absolute_out_dir / "logs" / "recorder.ready";
  // Starting N processes on a small host takes time: the recorder's matching of every agent,
  // the supervisor's grace before it declares a never-seen robot lost, and the plant's wait for
  // tick 0 grow with N.
  plan.recorder_ready_timeout_s = 10 + robots / 2;
  plan.run_timeout_s =
      options.timeout_s > 0.0 ? options.timeout_s : 60.0 + robots + 20.0 * scenario.duration_s;
  const std::string scenario_file = paths.scenario_file.string();
  // Every process but the agents runs on the base station.
  auto host_of = [&](ProcessKind kind, int robot_id) -> std::string {
    if (scenario.hosts.empty()) return "local";
    if (kind == ProcessKind::kAgent || kind == ProcessKind::kDriver) {
      return scenario.HostOfRobot(robot_id)->name;
    }
    return base->name;
  };
  auto add = [&](ProcessKind kind, std::string name, int robot_id, fs::path executable,
                 ProcessCommandLine command_line, const std::string& log_name) {
    const std::string host = host_of(kind, robot_id);
    if (network.mode == Mode::kOneOfMany && host != network.only_host) return;
    std::string netns_path;
    if (network.mode == Mode::kNetns) netns_path = network.netns_path.at(host);
    plan.processes.push_back({kind, std::move(name), robot_id, host, std::move(netns_path),
                              std::move(executable), std::move(command_line),
                              plan.logs_dir / (log_name + ".log")});
  };

  // The server first, so that every participant finds it.
  if (plan.start_discovery_server) {
    add(ProcessKind::kDiscoveryServer, "discovery server", 0, kDiscoveryServerExecutable, server,
        "discovery-server");
  }
  supervisor::SupervisorCommandLine supervisor;
  supervisor.scenario_file = scenario_file;
  supervisor.startup_grace_s = 10 + robots / 2;
  // Large convoys load the host enough for status liveliness to flap: a lost robot then rejoins
  // only after one liveliness lease of life, instead of re-chaining its neighbours on every
  // flap (a wall-clock hold: in a fast lockstep run it spans several seconds of sim time).
  supervisor.rejoin_hold_s = robots > kDiscoveryServerAboveRobots
                                 ? static_cast<double>(dds::kStatusLivelinessLeaseMs) / 1000.0
                                 : 0.0;
  // Startup admission: no robot is declared lost (no re-chain) until every robot is alive and
  // the plant has stepped tick 0, i.e. every agent is matched with the plant; at the end of
  // the startup grace at the latest. Starting processes starve running ones past the liveliness
  // lease: N = 32 on 2 cores lost 7 robots' liveliness before tick 0 and re-chained 14 times.
  supervisor.admit_after_run_start = true;
  supervisor.dds = plan.dds;
  add(ProcessKind::kSupervisor, "supervisor", 0, paths.bin_dir / "convoy-supervisor", supervisor,
      "supervisor");
  // The standby: the primary's command line and --standby (a weaker assignment writer that
  // follows the primary's and takes over within a lease of its death).
  if (scenario.supervisor.standby) {
    supervisor.standby = true;
    add(ProcessKind::kSupervisor, "standby supervisor", 0, paths.bin_dir / "convoy-supervisor",
        supervisor, "supervisor-standby");
  }
  // The recorder starts before the plant, so that it sees tick 0, and stops after everything it
  // records, so that it has every answer of the last tick before it writes its footer.
  if (plan.record) {
    recorder::RecorderCommandLine recorder;
    recorder.scenario_file = scenario_file;
    recorder.out_path = plan.record_file.string();
    recorder.plant = run::ToString(options.plant);
    recorder.ready_file = plan.recorder_ready_file.string();
    recorder.dds = plan.dds;
    add(ProcessKind::kRecorder, "recorder", 0, paths.bin_dir / "convoy-record", recorder,
        "recorder");
  }
  for (const scenario::RobotConfig& robot : scenario.robots) {
    agents::AgentCommandLine agent;
    agent.robot_id = robot.id;
    agent.scenario_file = scenario_file;
    agent.dds = plan.dds;
    add(ProcessKind::kAgent, "agent " + std::to_string(robot.id), robot.id,
        paths.bin_dir / "convoy-agent", agent, "agent-" + std::to_string(robot.id));
    if (!robot.driver) continue;
    // Hardware in the loop: the robot's driver, on the boards the plant links in the run's
    // directory (it opens them again every 200 ms until the plant has made them).
    driver_app::DriverCommandLine driver;
    driver.robot_id = robot.id;
    driver.scenario_file = scenario_file;
    for (int board = 0; board < robot.driver->Boards(); ++board) {
      driver.devices.push_back(plant_app::BoardDevicePath(paths.absolute_out_dir, robot.id, board,
                                                          robot.driver->Boards())
                                   .string());
    }
    driver.dds = plan.dds;
    add(ProcessKind::kDriver, "driver " + std::to_string(robot.id), robot.id,
        paths.bin_dir / "convoy-driver", driver, "driver-" + std::to_string(robot.id));
  }
  // The plant last: tick 0 goes out once everything that answers or records it is up.
  plant_app::PlantCommandLine plant;
  plant.scenario_file = scenario_file;
  plant.plant = options.plant;
  if (options.mode) {
    plant.mode = *options.mode == "realtime" ? scenario::PlantConfig::Mode::kRealTime
                                             : scenario::PlantConfig::Mode::kLockstep;
  }
  plant.out_dir = paths.absolute_out_dir.string();
  plant.summary_mode = "launch";
  plant.startup_timeout_s = 30 + robots;
  plant.recorder_wait_s = plan.record ? kRecorderSummaryWaitS : 0.0;
  // Sim time starts once the supervisor judges robots by liveliness (a scripted fault is then
  // judged when it happens); it admits at the end of its startup grace at the latest.
  plant.admission_wait_s = supervisor.startup_grace_s + kAdmissionEventMarginS;
  // A lockstep plant holds at each scripted fault's tick until this launcher has applied it: sim
  // time may run at 10 times real time, and a kill polled 20 ms late would land 0.2 s late (or
  // seconds on a loaded host). A robot host's share (--host) applies its own agents' faults
  // while the base station's launcher answers for the plant: no hold there.
  if (network.mode != Mode::kOneOfMany)
    plant.fault_hold_s = FaultSchedule(scenario.faults).SimTimes();
  plant.dds = plan.dds;
  if (options.view) {
    plant.view_port = options.view_port;
    plant.view_address = options.view_address;
  }
  add(ProcessKind::kPlant, "plant", 0, paths.bin_dir / "convoy-plant", plant, "plant");
  return plan;
}

}  // namespace convoy::launcher
