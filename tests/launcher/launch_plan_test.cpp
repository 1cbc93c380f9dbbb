// The plan of `convoy launch` for the deploy scenarios, without starting anything: which
// processes in which order, each one's command line, and the discovery and participant-profile
// decisions (the scenario's dds.profile and dds.discovery_server are honoured).
#include "convoy/launcher/launch_plan.hpp"

#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "convoy/dds/topics.hpp"
#include "convoy/plant_app/simulated_boards.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {
namespace {

namespace fs = std::filesystem;

const fs::path kScenarios = CONVOY_SCENARIO_DIR;
constexpr std::uint32_t kDomain = 17;

scenario::Scenario Load(const std::string& name) {
  return scenario::LoadScenario((kScenarios / name).string());
}

LaunchPaths Paths(const std::string& scenario_name) {
  LaunchPaths paths;
  paths.bin_dir = "/opt/convoy/bin";
  paths.out_dir = "out/run";
  paths.absolute_out_dir = "/work/out/run";
  paths.scenario_file = kScenarios / scenario_name;
  paths.profiles_file = "/opt/convoy/dds/convoy_profiles.xml";
  return paths;
}

LaunchPlan Plan(const scenario::Scenario& scenario, const std::string& scenario_name,
                const LaunchOptions& options = {}) {
  return MakeLaunchPlan(scenario, options, Paths(scenario_name), kDomain);
}

LaunchPlan Plan(const std::string& scenario_name, const LaunchOptions& options = {}) {
  return Plan(Load(scenario_name), scenario_name, options);
}

std::vector<std::string> Names(const LaunchPlan& plan) {
  std::vector<std::string> names;
  for (const PlannedProcess& process : plan.processes) names.push_back(process.name);
  return names;
}

// The DDS options of a DDS participant's command line (the discovery server has none).
const dds::DdsOptions* DdsOf(const PlannedProcess& process) {
  return std::visit(
      [](const auto& command_line) -> const dds::DdsOptions* {
        if constexpr (requires { command_line.dds; }) {
          return &command_line.dds;
        } else {
          return nullptr;
        }
      },
      process.command_line);
}

// Every DDS participant of the plan gets exactly `expected`.
void ExpectEveryChildDds(const LaunchPlan& plan, const dds::DdsOptions& expected) {
  for (const PlannedProcess& process : plan.processes) {
    const dds::DdsOptions* options = DdsOf(process);
    if (process.kind == ProcessKind::kDiscoveryServer) {
      EXPECT_EQ(options, nullptr);
      continue;
    }
    ASSERT_NE(options, nullptr) << process.name;
    EXPECT_EQ(*options, expected) << process.name;
  }
  EXPECT_EQ(plan.dds, expected);
}

// host_local: a plain launch on one host with the launch's own profiles (launch_plan.cpp).
dds::DdsOptions Dds(const std::string& profile, const std::string& server = "",
                    bool host_local = false) {
  dds::DdsOptions options;
  options.domain_id = kDomain;
  options.profiles_file = "/opt/convoy/dds/convoy_profiles.xml";
  options.participant_profile = profile;
  options.discovery_server = server;
  options.host_local = host_local;
  return options;
}
constexpr bool kHostLocal = true;

template <typename CommandLine>
const CommandLine& CommandLineOf(const LaunchPlan& plan, ProcessKind kind) {
  for (const PlannedProcess& process : plan.processes) {
    if (process.kind == kind) return std::get<CommandLine>(process.command_line);
  }
  throw std::logic_error("no such process in the plan");
}

TEST(LaunchPlan, PaperSimIsPlantSupervisorRecorderAndTwoAgentsOnSimpleDiscovery) {
  const LaunchPlan plan = Plan("paper-sim.pbtxt");
  EXPECT_EQ(Names(plan),
            (std::vector<std::string>{"supervisor", "recorder", "agent 1", "agent 2", "plant"}));
  EXPECT_EQ(plan.domain_id, kDomain);
  EXPECT_FALSE(plan.discovery_server);
  EXPECT_FALSE(plan.start_discovery_server);
  ExpectEveryChildDds(plan, Dds("convoy_default", "", kHostLocal));
  for (const PlannedProcess& process : plan.processes) {
    EXPECT_EQ(process.host, "local");
    EXPECT_EQ(process.Argv().front(), process.executable.string());
  }
  const std::vector<std::string> logs{"supervisor.log", "recorder.log", "agent-1.log",
                                      "agent-2.log", "plant.log"};
  for (std::size_t i = 0; i < logs.size(); ++i) {
    EXPECT_EQ(plan.processes[i].log_file, fs::path("out/run/logs") / logs[i]);
  }
  EXPECT_EQ(plan.processes[0].executable, fs::path("/opt/convoy/bin/convoy-supervisor"));
  EXPECT_EQ(plan.processes[4].executable, fs::path("/opt/convoy/bin/convoy-plant"));

  const auto& agent = std::get<agents::AgentCommandLine>(plan.processes[3].command_line);
  EXPECT_EQ(agent.robot_id, 2);
  EXPECT_EQ(plan.processes[3].robot_id, 2);
  EXPECT_EQ(agent.scenario_file, (kScenarios / "paper-sim.pbtxt").string());

  const auto& plant = CommandLineOf<plant_app::PlantCommandLine>(plan, ProcessKind::kPlant);
  EXPECT_EQ(plant.plant, run::PlantKind::kBullet);
  EXPECT_FALSE(plant.mode);  // the scenario's
  EXPECT_EQ(plant.out_dir, "/work/out/run");
  EXPECT_EQ(plant.summary_mode, "launch");
  EXPECT_DOUBLE_EQ(plant.startup_timeout_s, 32.0);  // 30 s + 1 s per robot
  EXPECT_DOUBLE_EQ(plant.recorder_wait_s, kRecorderSummaryWaitS);

  EXPECT_TRUE(plan.record);
  const auto& recorder = CommandLineOf<recorder::RecorderCommandLine>(plan, ProcessKind::kRecorder);
  EXPECT_EQ(recorder.out_path, "/work/out/run/run.record");
  EXPECT_EQ(recorder.ready_file, "/work/out/run/logs/recorder.ready");
  EXPECT_EQ(recorder.plant, "bullet");
  EXPECT_EQ(plan.recorder_ready_file, fs::path(recorder.ready_file));
  EXPECT_DOUBLE_EQ(plan.recorder_ready_timeout_s, 11.0);  // 10 s + 0.5 s per robot

  const auto& supervisor =
      CommandLineOf<supervisor::SupervisorCommandLine>(plan, ProcessKind::kSupervisor);
  EXPECT_DOUBLE_EQ(supervisor.startup_grace_s, 11.0);
  EXPECT_DOUBLE_EQ(supervisor.rejoin_hold_s, 0.0);
  EXPECT_TRUE(supervisor.admit_after_run_start);  // startup admission waits for tick 0
  // 60 s + 1 s per robot + 20 x the duration.
  EXPECT_DOUBLE_EQ(plan.run_timeout_s, 60.0 + 2.0 + 20.0 * 60.0);
}

TEST(LaunchPlan, PaperHilStartsEachRobotsDriverOnThePlantsBoardAfterItsAgent) {
  const LaunchPlan plan = Plan("paper-hil.pbtxt");
  EXPECT_EQ(Names(plan), (std::vector<std::string>{"supervisor", "recorder", "agent 1", "driver 1",
                                                   "agent 2", "driver 2", "plant"}));
  for (const int robot_id : {1, 2}) {
    const PlannedProcess& process = plan.processes[static_cast<std::size_t>(2 * robot_id + 1)];
    EXPECT_EQ(process.kind, ProcessKind::kDriver);
    EXPECT_EQ(process.robot_id, robot_id);
    EXPECT_EQ(process.executable, fs::path("/opt/convoy/bin/convoy-driver"));
    EXPECT_EQ(process.log_file,
              fs::path("out/run/logs") / ("driver-" + std::to_string(robot_id) + ".log"));
    const auto& driver = std::get<driver_app::DriverCommandLine>(process.command_line);
    EXPECT_EQ(driver.robot_id, robot_id);
    EXPECT_EQ(driver.scenario_file, (kScenarios / "paper-hil.pbtxt").string());
    // Where the plant links the board: the run's absolute directory.
    EXPECT_EQ(driver.devices,
              (std::vector<std::string>{"/work/out/run/boards/robot-" + std::to_string(robot_id)}));
    EXPECT_EQ(driver.devices.front(),
              plant_app::BoardDevicePath("/work/out/run", robot_id, 0, 1).string());
    EXPECT_EQ(driver.dds,
              CommandLineOf<plant_app::PlantCommandLine>(plan, ProcessKind::kPlant).dds);
  }
  EXPECT_EQ(plant_app::BoardDevicePath("/o", 3, 1, 2), fs::path("/o/boards/robot-3-board-2"));
}

TEST(LaunchPlan, Convoy10IsTenAgentsOnSimpleDiscovery) {
  const LaunchPlan plan = Plan("convoy-10.pbtxt");
  ASSERT_EQ(plan.processes.size(), 13u);
  EXPECT_EQ(plan.processes.front().kind, ProcessKind::kSupervisor);
  EXPECT_EQ(plan.processes.back().kind, ProcessKind::kPlant);
  std::vector<int> agents;
  for (const PlannedProcess& process : plan.processes) {
    if (process.kind == ProcessKind::kAgent) agents.push_back(process.robot_id);
  }
  EXPECT_EQ(agents, (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_FALSE(plan.discovery_server);
  ExpectEveryChildDds(plan, Dds("convoy_default", "", kHostLocal));
  const auto& supervisor =
      CommandLineOf<supervisor::SupervisorCommandLine>(plan, ProcessKind::kSupervisor);
  EXPECT_DOUBLE_EQ(supervisor.startup_grace_s, 15.0);
  EXPECT_DOUBLE_EQ(supervisor.rejoin_hold_s, 0.0);
  EXPECT_TRUE(
      CommandLineOf<plant_app::PlantCommandLine>(plan, ProcessKind::kPlant).fault_hold_s.empty())
      << "no scripted fault: no hold";
}

// The plant holds at each sim-time fault (a kill at 20 s, a restart at 40 s) until the launcher
// says it applied it.
TEST(LaunchPlan, ThePlantHoldsAtEachScriptedFaultsSimTime) {
  const LaunchPlan plan = Plan("convoy-10-loss.pbtxt");
  EXPECT_EQ(CommandLineOf<plant_app::PlantCommandLine>(plan, ProcessKind::kPlant).fault_hold_s,
            (std::vector<double>{20.0, 40.0}));
}

TEST(LaunchPlan, Convoy32StartsADiscoveryServerFirstAndEveryChildIsItsClient) {
  const LaunchPlan plan = Plan("convoy-32.pbtxt");
  ASSERT_EQ(plan.processes.size(), 36u);
  const PlannedProcess& server = plan.processes.front();
  EXPECT_EQ(server.kind, ProcessKind::kDiscoveryServer);
  EXPECT_EQ(server.name, "discovery server");
  EXPECT_EQ(server.log_file, fs::path("out/run/logs/discovery-server.log"));
  const int port = kDiscoveryServerBasePort + static_cast<int>(kDomain);
  EXPECT_EQ(server.Argv(), (std::vector<std::string>{kDiscoveryServerExecutable, "-i", "0", "-l",
                                                     "127.0.0.1", "-p", std::to_string(port)}));
  EXPECT_TRUE(plan.discovery_server);
  EXPECT_TRUE(plan.start_discovery_server);
  ExpectEveryChildDds(
      plan, Dds("convoy_discovery_client", "127.0.0.1:" + std::to_string(port), kHostLocal));
  // A loaded host: liveliness flaps, so a lost robot rejoins after one lease of life.
  const auto& supervisor =
      CommandLineOf<supervisor::SupervisorCommandLine>(plan, ProcessKind::kSupervisor);
  EXPECT_DOUBLE_EQ(supervisor.rejoin_hold_s, 0.5);
  EXPECT_DOUBLE_EQ(supervisor.startup_grace_s, 26.0);
  const auto& plant = CommandLineOf<plant_app::PlantCommandLine>(plan, ProcessKind::kPlant);
  EXPECT_DOUBLE_EQ(plant.startup_timeout_s, 62.0);
  // The agent's command line carries the server.
  const std::vector<std::string> argv = plan.processes[3].Argv();
  const auto at = std::find(argv.begin(), argv.end(), "--discovery-server");
  ASSERT_NE(at, argv.end());
  EXPECT_EQ(*(at + 1), "127.0.0.1:" + std::to_string(port));
}

TEST(LaunchPlan, TheScenariosProfileGoesToEveryChild) {
  scenario::Scenario paper = Load("paper-sim.pbtxt");
  paper.dds.profile = "convoy_udp_only";
  ExpectEveryChildDds(Plan(paper, "paper-sim.pbtxt"), Dds("convoy_udp_only"));
  // With a discovery server too: the profile is the scenario's, the server still the launch's.
  LaunchOptions server;
  server.discovery = "server";
  ExpectEveryChildDds(
      Plan(paper, "paper-sim.pbtxt", server),
      Dds("convoy_udp_only", "127.0.0.1:" + std::to_string(kDiscoveryServerBasePort + 17)));
  scenario::Scenario big = Load("convoy-32.pbtxt");
  big.dds.profile = "convoy_discovery_client_udp_only";
  const LaunchPlan plan = Plan(big, "convoy-32.pbtxt");
  EXPECT_EQ(plan.processes.front().kind, ProcessKind::kDiscoveryServer);
  ExpectEveryChildDds(plan, Dds("convoy_discovery_client_udp_only",
                                "127.0.0.1:" + std::to_string(kDiscoveryServerBasePort + 17)));
}

TEST(LaunchPlan, AScenarioFilesDdsBlockIsHonoured) {
  // paper-sim with a dds block, as a user writes it: its profile and its discovery server.
  std::ifstream in(kScenarios / "paper-sim.pbtxt");
  std::stringstream text;
  text << in.rdbuf()
       << "dds { profile: \"convoy_udp_only\" discovery: SERVER"
          " discovery_server: \"localhost:12001\" }\n";
  const fs::path file = fs::temp_directory_path() /
                        ("convoy-launch-plan-test-" + std::to_string(::getpid()) + ".pbtxt");
  std::ofstream(file) << text.str();
  const scenario::Scenario scenario = scenario::LoadScenario(file.string());
  fs::remove(file);
  EXPECT_TRUE(scenario.dds.discovery_server_given);
  EXPECT_FALSE(Load("paper-sim.pbtxt").dds.discovery_server_given);
  const LaunchPlan plan = Plan(scenario, "paper-sim.pbtxt");
  EXPECT_TRUE(plan.start_discovery_server);
  EXPECT_EQ(std::get<DiscoveryServerCommandLine>(plan.processes.front().command_line).port, 12001);
  ExpectEveryChildDds(plan, Dds("convoy_udp_only", "127.0.0.1:12001"));
  // The command line still decides simple or server; the profile stays the scenario's.
  LaunchOptions simple;
  simple.discovery = "simple";
  ExpectEveryChildDds(Plan(scenario, "paper-sim.pbtxt", simple), Dds("convoy_udp_only"));
}

TEST(LaunchPlan, NoRecordHasNoRecorderAndThePlantDoesNotWaitForOne) {
  LaunchOptions options;
  options.record = false;
  const LaunchPlan plan = Plan("paper-sim.pbtxt", options);
  EXPECT_FALSE(plan.record);
  EXPECT_EQ(Names(plan), (std::vector<std::string>{"supervisor", "agent 1", "agent 2", "plant"}));
  const auto& plant = CommandLineOf<plant_app::PlantCommandLine>(plan, ProcessKind::kPlant);
  EXPECT_DOUBLE_EQ(plant.recorder_wait_s, 0.0);
}

TEST(LaunchPlan, DiscoveryForcedSimpleOrServer) {
  LaunchOptions simple;
  simple.discovery = "simple";
  const LaunchPlan big_simple = Plan("convoy-32.pbtxt", simple);
  EXPECT_FALSE(big_simple.discovery_server);
  EXPECT_EQ(big_simple.processes.size(), 35u);
  EXPECT_EQ(big_simple.processes.front().kind, ProcessKind::kSupervisor);
  ExpectEveryChildDds(big_simple, Dds("convoy_default", "", kHostLocal));

  LaunchOptions server;
  server.discovery = "server";
  const LaunchPlan small_server = Plan("paper-sim.pbtxt", server);
  EXPECT_TRUE(small_server.start_discovery_server);
  EXPECT_EQ(Names(small_server),
            (std::vector<std::string>{"discovery server", "supervisor", "recorder", "agent 1",
                                      "agent 2", "plant"}));
  ExpectEveryChildDds(
      small_server, Dds("convoy_discovery_client",
                        "127.0.0.1:" + std::to_string(kDiscoveryServerBasePort + 17), kHostLocal));

  // "auto" follows the scenario's dds.discovery.
  scenario::Scenario paper = Load("paper-sim.pbtxt");
  paper.dds.discovery = scenario::DdsConfig::Discovery::kServer;
  EXPECT_TRUE(Plan(paper, "paper-sim.pbtxt").discovery_server);
  scenario::Scenario big = Load("convoy-32.pbtxt");
  big.dds.discovery = scenario::DdsConfig::Discovery::kSimple;
  EXPECT_FALSE(Plan(big, "convoy-32.pbtxt").discovery_server);
  // The command line wins over the scenario.
  EXPECT_FALSE(Plan(paper, "paper-sim.pbtxt", simple).discovery_server);
}

// convoy-32 with dds.discovery_server set, as the loader leaves it.
scenario::Scenario Convoy32WithServer(const std::string& address) {
  scenario::Scenario scenario = Load("convoy-32.pbtxt");
  scenario.dds.discovery_server = address;
  scenario.dds.discovery_server_given = true;
  return scenario;
}

TEST(LaunchPlan, TheScenariosLocalDiscoveryServerIsStartedOnItsPort) {
  const LaunchPlan plan = Plan(Convoy32WithServer("localhost:12000"), "convoy-32.pbtxt");
  EXPECT_TRUE(plan.start_discovery_server);
  EXPECT_EQ(plan.processes.front().Argv(),
            (std::vector<std::string>{kDiscoveryServerExecutable, "-i", "0", "-l", "127.0.0.1",
                                      "-p", "12000"}));
  ExpectEveryChildDds(plan, Dds("convoy_discovery_client", "127.0.0.1:12000", kHostLocal));
}

TEST(LaunchPlan, TheScenariosRemoteDiscoveryServerIsOnlyConnectedTo) {
  const scenario::Scenario big = Convoy32WithServer("10.1.2.3:11811");
  const LaunchPlan plan = Plan(big, "convoy-32.pbtxt");
  EXPECT_TRUE(plan.discovery_server);
  EXPECT_FALSE(plan.start_discovery_server);
  EXPECT_EQ(plan.processes.front().kind, ProcessKind::kSupervisor);
  for (const PlannedProcess& process : plan.processes) {
    EXPECT_NE(process.kind, ProcessKind::kDiscoveryServer);
  }
  ExpectEveryChildDds(plan, Dds("convoy_discovery_client", "10.1.2.3:11811", kHostLocal));
  // Under SIMPLE discovery the address is not used.
  LaunchOptions simple;
  simple.discovery = "simple";
  ExpectEveryChildDds(Plan(big, "convoy-32.pbtxt", simple), Dds("convoy_default", "", kHostLocal));
}

// Not inlined: GCC 12 warns (-Wmaybe-uninitialized, a false positive) about an optional<string>
// assigned in the test body.
[[gnu::noinline]] LaunchOptions WithMode(const std::string& mode) {
  LaunchOptions options;
  options.mode = mode;
  return options;
}

TEST(LaunchPlan, ModePlantAndTimeoutFromTheOptions) {
  LaunchOptions realtime = WithMode("realtime");
  realtime.plant = run::PlantKind::kModel;
  realtime.timeout_s = 42.0;
  const LaunchPlan plan = Plan("paper-sim.pbtxt", realtime);
  const auto& plant = CommandLineOf<plant_app::PlantCommandLine>(plan, ProcessKind::kPlant);
  EXPECT_EQ(plant.mode, scenario::PlantConfig::Mode::kRealTime);
  EXPECT_EQ(plant.plant, run::PlantKind::kModel);
  EXPECT_EQ(CommandLineOf<recorder::RecorderCommandLine>(plan, ProcessKind::kRecorder).plant,
            "model");
  EXPECT_DOUBLE_EQ(plan.run_timeout_s, 42.0);
  const LaunchPlan lockstep_plan = Plan("paper-sim.pbtxt", WithMode("lockstep"));
  EXPECT_EQ(CommandLineOf<plant_app::PlantCommandLine>(lockstep_plan, ProcessKind::kPlant).mode,
            scenario::PlantConfig::Mode::kLockstep);
}

}  // namespace
}  // namespace convoy::launcher

namespace convoy::launcher {
namespace {

// --hosts netns: every process in its host's namespace (agents on their robot computers, the
// rest on the base station), all UDP-only clients of the discovery server on the base station.
TEST(LaunchPlan, NetnsPlacesEveryProcessInItsHostsNamespaceOnUdpOnly) {
  const scenario::Scenario scenario = Load("distributed-10.pbtxt");
  HostNetwork network;
  network.mode = HostNetwork::Mode::kNetns;
  network.base_address = "10.213.17.1";
  for (const scenario::HostConfig& host : scenario.hosts) {
    network.netns_path[host.name] = "/run/netns/convoy-1-" + host.name;
  }
  const LaunchPlan plan =
      MakeLaunchPlan(scenario, {}, Paths("distributed-10.pbtxt"), kDomain, network);
  ASSERT_EQ(plan.processes.size(), 14u) << "server, supervisor, recorder, 10 agents, plant";
  EXPECT_EQ(plan.processes.front().kind, ProcessKind::kDiscoveryServer);
  EXPECT_EQ(plan.processes.front().Argv(),
            (std::vector<std::string>{kDiscoveryServerExecutable, "-i", "0", "-l", "10.213.17.1",
                                      "-p", "11811"}));
  ExpectEveryChildDds(plan, Dds("convoy_discovery_client_udp_only", "10.213.17.1:11811"));
  for (const PlannedProcess& process : plan.processes) {
    const std::string host =
        process.kind == ProcessKind::kAgent ? "r" + std::to_string(process.robot_id) : "base";
    EXPECT_EQ(process.host, host) << process.name;
    EXPECT_EQ(process.netns_path, "/run/netns/convoy-1-" + host) << process.name;
  }
}

// Secured across hosts: no discovery server (Fast DDS 2.9.1 cannot secure one); every child
// gets the launch's copy of the profiles with the hosts as initial peers.
TEST(LaunchPlan, SecuredNetnsAnnouncesToEveryHostWithoutADiscoveryServer) {
  const scenario::Scenario scenario = Load("distributed-10.pbtxt");
  HostNetwork network;
  network.mode = HostNetwork::Mode::kNetns;
  network.base_address = "10.213.17.1";
  network.peer_addresses = {"10.213.17.254", "10.213.17.1", "10.213.17.2"};
  for (const scenario::HostConfig& host : scenario.hosts) {
    network.netns_path[host.name] = "/run/netns/convoy-1-" + host.name;
  }
  LaunchOptions options;
  options.keystore = "/keys/lab";
  const LaunchPlan plan =
      MakeLaunchPlan(scenario, options, Paths("distributed-10.pbtxt"), kDomain, network);
  ASSERT_EQ(plan.processes.size(), 13u) << "supervisor, recorder, 10 agents, plant: no server";
  EXPECT_FALSE(plan.discovery_server);
  EXPECT_EQ(plan.initial_peers, network.peer_addresses);
  EXPECT_EQ(plan.source_profiles_file, "/opt/convoy/dds/convoy_profiles.xml");
  dds::DdsOptions expected = Dds(dds::kInitialPeersParticipantProfile);
  expected.profiles_file = "/work/out/run/logs/dds_profiles.xml";
  expected.keystore = "/keys/lab";
  ExpectEveryChildDds(plan, expected);
}

TEST(LaunchPlan, TheInitialPeersProfileIsAddedToTheProfiles) {
  const std::string source =
      "<dds>\n  <profiles>\n    <participant profile_name=\"a\"/>\n"
      "  </profiles>\n</dds>\n";
  const std::string xml = InitialPeersProfiles(source, {"10.0.0.1", "10.0.0.2"});
  EXPECT_EQ(xml.rfind(source.substr(0, source.find("  </profiles>")), 0), 0u) << xml;
  const std::size_t profile = xml.find("<participant profile_name=\"convoy_initial_peers\">");
  ASSERT_NE(profile, std::string::npos) << xml;
  EXPECT_LT(profile, xml.find("</profiles>")) << xml;
  EXPECT_NE(xml.find("<locator><udpv4><address>10.0.0.1</address></udpv4></locator>"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("<address>10.0.0.2</address>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<useBuiltinTransports>false</useBuiltinTransports>"), std::string::npos);
  EXPECT_THROW(InitialPeersProfiles("<dds/>", {"10.0.0.1"}), std::invalid_argument);
}

// --host NAME: only that host's processes; a robot host connects to the base station's server,
// the base station starts it.
TEST(LaunchPlan, OneHostsShareOfAMultiMachineRun) {
  scenario::Scenario scenario = Load("distributed-10.pbtxt");
  HostNetwork network;
  network.mode = HostNetwork::Mode::kOneOfMany;
  network.only_host = "r3";
  EXPECT_THROW(MakeLaunchPlan(scenario, {}, Paths("distributed-10.pbtxt"), kDomain, network),
               std::invalid_argument)
      << "no base station address and no dds.discovery_server: nowhere to find the server";
  network.base_address = "192.168.1.10";
  LaunchPlan plan = MakeLaunchPlan(scenario, {}, Paths("distributed-10.pbtxt"), kDomain, network);
  ASSERT_EQ(plan.processes.size(), 1u);
  EXPECT_EQ(plan.processes[0].name, "agent 3");
  EXPECT_FALSE(plan.start_discovery_server);
  ExpectEveryChildDds(plan, Dds("convoy_discovery_client", "192.168.1.10:11811"));
  network.only_host = "base";
  scenario::Fault kill;  // robot 3's agent, killed by r3's launcher
  kill.kind = scenario::Fault::Kind::kKill;
  kill.at_s = 5.0;
  kill.robot_id = 3;
  scenario.faults.push_back(kill);
  plan = MakeLaunchPlan(scenario, {}, Paths("distributed-10.pbtxt"), kDomain, network);
  ASSERT_EQ(plan.processes.size(), 4u) << "server, supervisor, recorder, plant";
  EXPECT_TRUE(
      CommandLineOf<plant_app::PlantCommandLine>(plan, ProcessKind::kPlant).fault_hold_s.empty())
      << "the robot hosts' launchers apply their agents' faults: the base station cannot answer";
  EXPECT_TRUE(plan.start_discovery_server);
  EXPECT_EQ(plan.processes.front().kind, ProcessKind::kDiscoveryServer);
  EXPECT_EQ(plan.processes.back().kind, ProcessKind::kPlant);
}

}  // namespace
}  // namespace convoy::launcher

namespace convoy::launcher {
namespace {

// supervisor { standby: true }: a second supervisor right after the primary, with the primary's
// command line and --standby; the scripted supervisor faults act on the primary (the first).
TEST(LaunchPlan, AStandbySupervisorFollowsThePrimary) {
  const std::string file = "../../tests/distributed/scenarios/d5-supervisor-dies.pbtxt";
  const LaunchPlan plan = Plan(file);
  std::vector<const PlannedProcess*> supervisors;
  for (const PlannedProcess& process : plan.processes) {
    if (process.kind == ProcessKind::kSupervisor) supervisors.push_back(&process);
  }
  ASSERT_EQ(supervisors.size(), 2u);
  EXPECT_EQ(supervisors[0]->name, "supervisor");
  EXPECT_EQ(supervisors[1]->name, "standby supervisor");
  EXPECT_EQ(supervisors[1]->log_file, fs::path("out/run/logs/supervisor-standby.log"));
  auto primary = std::get<supervisor::SupervisorCommandLine>(supervisors[0]->command_line);
  auto standby = std::get<supervisor::SupervisorCommandLine>(supervisors[1]->command_line);
  EXPECT_FALSE(primary.standby);
  EXPECT_TRUE(standby.standby);
  standby.standby = false;
  EXPECT_EQ(standby, primary) << "the standby runs the primary's command line";
}

}  // namespace
}  // namespace convoy::launcher
