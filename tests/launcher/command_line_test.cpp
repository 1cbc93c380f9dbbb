// Every child's command line as `convoy launch` writes it (ToArgs) and as the child's main reads
// it (the Add...CommandLine function it registers): parsing ToArgs() back gives the same
// struct, for values other than the defaults in every field, so the two cannot drift.
#include <gtest/gtest.h>

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "convoy/agents/app/agent_command_line.hpp"
#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/participant.hpp"
#include "convoy/driver_app/driver_command_line.hpp"
#include "convoy/launcher/discovery_server.hpp"
#include "convoy/plant_app/plant_command_line.hpp"
#include "convoy/recorder/recorder_command_line.hpp"
#include "convoy/supervisor/supervisor_command_line.hpp"

namespace convoy::launcher {
namespace {

const std::string kScenario = std::string(CONVOY_SCENARIO_DIR) + "/paper-sim.pbtxt";

// Parses `args` with `add` registering a fresh CommandLine on a fresh app; CLI11's exceptions
// go through (a test expecting a rejection catches CLI::ParseError).
template <typename CommandLine, typename Add>
CommandLine Parse(const std::vector<std::string>& args, Add add) {
  CLI::App app{"test"};
  CommandLine parsed;
  add(app, parsed);
  std::vector<const char*> argv{"program"};
  for (const std::string& arg : args) argv.push_back(arg.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
  return parsed;
}

template <typename CommandLine, typename Add>
CommandLine RoundTrip(const CommandLine& original, Add add) {
  return Parse<CommandLine>(original.ToArgs(), add);
}

// AddDdsOptions with the default help texts (a function pointer would lose the default).
void AddDds(CLI::App& app, dds::DdsOptions& options) { dds::AddDdsOptions(app, options); }

// A profiles file that exists (--profiles-file is checked at parse).
const std::string& SomeProfilesFile() {
  static const std::string path = dds::ResolveProfilesFile();
  return path;
}

dds::DdsOptions SomeDds() {
  dds::DdsOptions options;
  options.domain_id = 217;
  options.profiles_file = SomeProfilesFile();
  options.participant_profile = "convoy_udp_only";
  options.discovery_server = "10.0.0.7:12345";
  options.host_local = true;
  return options;
}

TEST(CommandLine, DdsOptionsRoundTrip) {
  const dds::DdsOptions options = SomeDds();
  EXPECT_EQ(RoundTrip(options, AddDds), options);
  // Unset options stay unset: the program's defaults (the scenario's) apply.
  EXPECT_TRUE(dds::DdsOptions().ToArgs().empty());
  EXPECT_EQ(RoundTrip(dds::DdsOptions(), AddDds), dds::DdsOptions());
}

TEST(CommandLine, DdsOptionsDefaultsComeFromTheScenarioThenConvoyDefault) {
  dds::DdsOptions options;
  EXPECT_EQ(options.DomainOr(7), 7u);
  EXPECT_EQ(options.ProfileOr(""), "convoy_default");
  EXPECT_EQ(options.ProfileOr("convoy_udp_only"), "convoy_udp_only");
  options = SomeDds();
  EXPECT_EQ(options.DomainOr(7), 217u);
  EXPECT_EQ(options.ProfileOr("convoy_default"), "convoy_udp_only");
  // Configure fills a process's config the same way.
  struct ProcessConfig {
    std::uint32_t domain_id = 0;
    std::string profiles_file, participant_profile, discovery_server, keystore;
    bool host_local_user_data = false;
  } config;
  dds::DdsOptions().Configure(config, 7, "convoy_udp_only", "/scenario/keystore");
  EXPECT_EQ(config.domain_id, 7u);
  EXPECT_EQ(config.participant_profile, "convoy_udp_only");
  EXPECT_TRUE(config.profiles_file.empty() && config.discovery_server.empty());
  EXPECT_EQ(config.keystore, "/scenario/keystore");  // the scenario's security.keystore
  EXPECT_FALSE(config.host_local_user_data);
  options.keystore = "/command/line/keystore";
  options.Configure(config, 7, "", "/scenario/keystore");
  EXPECT_EQ(config.keystore, "/command/line/keystore");  // --keystore first
  EXPECT_EQ(config.domain_id, 217u);
  EXPECT_EQ(config.profiles_file, SomeProfilesFile());
  EXPECT_EQ(config.participant_profile, "convoy_udp_only");
  EXPECT_EQ(config.discovery_server, "10.0.0.7:12345");
  EXPECT_TRUE(config.host_local_user_data);  // --host-local
}

TEST(CommandLine, DdsOptionsRejectADomainAbove232AndAServerWithoutPort) {
  auto parse = [](std::vector<std::string> args) { return Parse<dds::DdsOptions>(args, AddDds); };
  EXPECT_EQ(parse({"--domain", "232"}).domain_id, 232u);
  EXPECT_THROW(parse({"--domain", "233"}), CLI::ParseError);
  EXPECT_EQ(parse({"--discovery-server", "localhost:11811"}).discovery_server, "localhost:11811");
  EXPECT_THROW(parse({"--discovery-server", "localhost"}), CLI::ParseError);
  EXPECT_THROW(parse({"--discovery-server", "host:65536"}), CLI::ParseError);
  EXPECT_THROW(parse({"--discovery-server", ":11811"}), CLI::ParseError);
  // A profiles file that does not exist is bad input at parse (it used to abort later).
  EXPECT_THROW(parse({"--profiles-file", "/nonexistent.xml"}), CLI::ParseError);
}

// CLI::NonNegativeNumber and CLI::PositiveNumber let nan (and inf) through; the convoy's
// number checks do not.
TEST(CommandLine, FiniteNumberChecksRefuseNanInfAndTheWrongSign) {
  const auto accepts = [](const CLI::Validator& check, std::string text) {
    return check(text).empty();
  };
  const CLI::Validator non_negative = dds::FiniteNonNegativeNumber();
  const CLI::Validator positive = dds::FinitePositiveNumber();
  for (const char* good : {"0", "2.5", "1e3"}) EXPECT_TRUE(accepts(non_negative, good)) << good;
  for (const char* bad : {"nan", "inf", "-inf", "-1", "-0.5", "abc", "1.5s", ""}) {
    EXPECT_FALSE(accepts(non_negative, bad)) << bad;
    EXPECT_FALSE(accepts(positive, bad)) << bad;
  }
  EXPECT_FALSE(accepts(positive, "0"));
  EXPECT_TRUE(accepts(positive, "0.001"));
  EXPECT_EQ(non_negative(std::string("nan")), "expected a finite number >= 0, got \"nan\"");
}

TEST(CommandLine, AgentRoundTrip) {
  agents::AgentCommandLine agent;
  agent.robot_id = 17;
  agent.scenario_file = "/scenarios/convoy-32.pbtxt";
  agent.dds = SomeDds();
  EXPECT_EQ(RoundTrip(agent, agents::AddAgentCommandLine), agent);
}

TEST(CommandLine, DriverRoundTrip) {
  driver_app::DriverCommandLine driver;
  driver.robot_id = 2;
  driver.scenario_file = kScenario;
  driver.devices = {"/run/out/boards/robot-2-board-1", "/run/out/boards/robot-2-board-2"};
  driver.dds = SomeDds();
  EXPECT_EQ(RoundTrip(driver, driver_app::AddDriverCommandLine), driver);
  driver_app::DriverCommandLine on_a_robot;
  on_a_robot.robot_file = kScenario;  // checked: an existing file
  EXPECT_EQ(RoundTrip(on_a_robot, driver_app::AddDriverCommandLine), on_a_robot);
}

TEST(CommandLine, PlantRoundTrip) {
  plant_app::PlantCommandLine plant;
  plant.scenario_file = kScenario;  // checked: an existing file
  plant.plant = run::PlantKind::kModel;
  plant.mode = scenario::PlantConfig::Mode::kRealTime;
  plant.out_dir = "/tmp/out dir";
  plant.summary_mode = "sim-check";
  plant.startup_timeout_s = 62.25;
  plant.recorder_wait_s = 1e-7;  // std::to_string would write 0.000000
  plant.fault_hold_s = {20.0, 40.000000001};
  plant.dds = SomeDds();
  EXPECT_EQ(RoundTrip(plant, plant_app::AddPlantCommandLine), plant);
  plant.mode = scenario::PlantConfig::Mode::kLockstep;
  EXPECT_EQ(RoundTrip(plant, plant_app::AddPlantCommandLine), plant);
  plant.mode.reset();
  plant.out_dir.clear();
  EXPECT_EQ(RoundTrip(plant, plant_app::AddPlantCommandLine), plant);
}

TEST(CommandLine, SupervisorRoundTrip) {
  supervisor::SupervisorCommandLine supervisor;
  supervisor.scenario_file = "/scenarios/convoy-10.pbtxt";
  supervisor.startup_grace_s = 26;
  supervisor.rejoin_hold_s = 0.1;
  supervisor.dds = SomeDds();
  EXPECT_EQ(RoundTrip(supervisor, supervisor::AddSupervisorCommandLine), supervisor);
}

TEST(CommandLine, RecorderRoundTrip) {
  recorder::RecorderCommandLine recorder;
  recorder.scenario_file = "/scenarios/paper-sim.pbtxt";
  recorder.out_path = "/runs/a/run.record";
  recorder.plant = "bullet";
  recorder.ready_file = "/runs/a/logs/recorder.ready";
  recorder.dds = SomeDds();
  EXPECT_EQ(RoundTrip(recorder, recorder::AddRecorderCommandLine), recorder);
  recorder.plant = "model";
  recorder.ready_file.clear();
  EXPECT_EQ(RoundTrip(recorder, recorder::AddRecorderCommandLine), recorder);
}

TEST(CommandLine, DiscoveryServerArgsAreFastDiscoveryServers) {
  DiscoveryServerCommandLine server;
  server.port = 11828;
  EXPECT_EQ(server.ToArgs(),
            (std::vector<std::string>{"-i", "0", "-l", "127.0.0.1", "-p", "11828"}));
  server.server_id = 2;
  server.listen_address = "192.168.1.5";
  EXPECT_EQ(server.ToArgs(),
            (std::vector<std::string>{"-i", "2", "-l", "192.168.1.5", "-p", "11828"}));
}

}  // namespace
}  // namespace convoy::launcher
