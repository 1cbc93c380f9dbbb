// convoy-supervisor: formation assignments, liveliness watch, re-chaining and runtime commands
// for one convoy scenario (see convoy/supervisor/supervisor_app.hpp).
#include <CLI/CLI.hpp>
#include <atomic>
#include <exception>
#include <iostream>
#include <optional>
#include <string>

#include "convoy/dds/stop_signals.hpp"
#include "convoy/dds/topics.hpp"
#include "convoy/scenario/scenario.hpp"
#include "convoy/supervisor/supervisor_app.hpp"

namespace {

constexpr int kExitBadInput = 2;
constexpr int kExitFailed = 1;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "convoy-supervisor: publishes the formation assignments of a scenario (who follows whom,\n"
      "with which reference), watches the agents' status liveliness (MANUAL_BY_TOPIC) and\n"
      "deadlines, re-chains the convoy when a robot is lost or comes back, and executes\n"
      "`convoy ctl` commands. Logs one line per change on stdout, stamped with the sim time.\n"
      "SIGINT/SIGTERM: clean exit."};
  std::string scenario_path;
  std::optional<std::uint32_t> domain_id;
  convoy::supervisor::SupervisorOptions options;
  app.add_option("--scenario", scenario_path, "scenario file (protobuf text)")->required();
  app.add_option("--domain", domain_id, "DDS domain id (default: the scenario's dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--profiles-file", options.profiles_file,
                 "Fast DDS XML profiles (default: $CONVOY_DDS_PROFILES_FILE, else the convoy "
                 "profiles of the source tree or installation)");
  app.add_option("--participant-profile", options.participant_profile,
                 "participant profile name in the profiles file (default: the scenario's "
                 "dds.profile if set, else convoy_default)")
      ->default_str(convoy::dds::kDefaultParticipantProfile);
  app.add_option("--startup-grace-s", options.startup_grace_s,
                 "a robot with no status within this time of start is marked lost")
      ->default_str("10")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--rejoin-hold-s", options.rejoin_hold_s,
                 "a lost robot rejoins the formation once alive this long without being lost "
                 "again (0: at its first sign of life)")
      ->default_str("0")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);

  convoy::scenario::Scenario scenario;
  try {
    scenario = convoy::scenario::LoadScenario(scenario_path);
  } catch (const std::exception& error) {
    std::cerr << "convoy-supervisor: " << error.what() << "\n";
    return kExitBadInput;
  }
  options.domain_id = domain_id.value_or(static_cast<std::uint32_t>(scenario.dds.domain_id));
  if (app.count("--participant-profile") == 0 && !scenario.dds.profile.empty()) {
    options.participant_profile = scenario.dds.profile;
  }

  const std::atomic<bool>& stop_requested = convoy::dds::StopOnSignals();
  try {
    convoy::supervisor::SupervisorApp supervisor(scenario, options, std::cout);
    return supervisor.Run(&stop_requested);
  } catch (const std::exception& error) {
    std::cerr << "convoy-supervisor: " << error.what() << "\n";
    return kExitFailed;
  }
}
