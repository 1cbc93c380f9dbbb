// `convoy-plant`: the plant process of a convoy run (see plant_app.hpp and --help).
#include <csignal>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdio>
#include <exception>
#include <iostream>
#include <map>
#include <optional>
#include <string>

#include "convoy/plant_app/plant_app.hpp"
#include "convoy/scenario/scenario.hpp"

namespace {

using convoy::plant_app::PlantApp;

std::atomic<PlantApp*> g_app{nullptr};

extern "C" void OnSignal(int signal_number) {
  // Only an atomic store: async-signal-safe.
  PlantApp* app = g_app.load();
  if (app != nullptr) app->Stop(128 + signal_number);
}

void InstallSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{
      "convoy-plant: the plant process of a convoy run. It holds the true physics of every\n"
      "robot of the scenario (the Bullet world or the model of Eq. 2), publishes each robot's\n"
      "measured pose (convoy/pose, tick k stamped with sim time k * step_s), takes the agents'\n"
      "wheel torques (convoy/torques) and steps the plant.\n"
      "\n"
      "Lockstep (default): tick k waits for the torques of tick k from every robot whose\n"
      "assignment (convoy/assignment, from the supervisor) is not ROLE_OUT, re-publishing the\n"
      "missing robots' poses every --retry-ms; after plant.lockstep_deadline_ms of the scenario\n"
      "a missing robot counts as a deadline miss and its last torque is held (a RunEvent\n"
      "'deadline_miss' marks the first miss of each streak). Tick 0 waits up to\n"
      "--startup-timeout-s for every robot instead (discovery, agents starting): if one never\n"
      "answers, convoy-plant exits 1 naming it.\n"
      "Real time: a tick every step_s of wall clock, with the latest torques of each robot\n"
      "(zero-order hold); torques older than tick k-1 count as a deadline miss. Reports the\n"
      "real-time factor and the tick period p50/p99 (RunEvent 'realtime_stats').\n"
      "\n"
      "The run's figures (the indices J, as `convoy sim`) come from the true poses and the\n"
      "controller telemetry sent with the torques. With --out DIR it writes DIR/summary.json,\n"
      "DIR/summary.txt (the printed table) and DIR/ticks.csv, with every RunEvent received\n"
      "(convoy/event) in the summary. Progress: convoy/plant_status.\n"
      "\n"
      "Exit codes: 0 done; 1 run failed (DDS setup, startup timeout, output not written);\n"
      "2 bad scenario or command line; 130 / 143 on SIGINT / SIGTERM: it stops after the\n"
      "current tick and still writes the summary of the ticks done so far."};
  std::string scenario_path;
  std::optional<unsigned> domain;
  std::string profiles_file;
  std::optional<std::string> participant_profile;
  std::string plant_name = "bullet";
  std::optional<std::string> mode_name;
  std::string out_dir;
  std::string summary_mode = "launch";
  double startup_timeout_s = 30.0;
  double retry_ms = 20.0;
  double recorder_wait_s = 0.0;
  bool quiet = false;

  cli.add_option("--scenario", scenario_path, "scenario file (protobuf text)")
      ->required()
      ->check(CLI::ExistingFile);
  cli.add_option("--domain", domain, "DDS domain id (default: the scenario's dds.domain_id)")
      ->check(CLI::Range(0u, 232u));
  cli.add_option("--profiles-file", profiles_file,
                 "Fast DDS XML profiles (default: $CONVOY_DDS_PROFILES_FILE, else the source "
                 "tree's or the installed deploy/dds/convoy_profiles.xml)");
  cli.add_option("--participant-profile", participant_profile,
                 "participant profile name (default: the scenario's dds.profile if set, else "
                 "convoy_default)");
  cli.add_option("--plant", plant_name, "plant: bullet (rigid bodies) or model (Eq. 2, RK4)")
      ->check(CLI::IsMember({"bullet", "model"}))
      ->capture_default_str();
  cli.add_option("--mode", mode_name, "lockstep or realtime (default: the scenario's plant.mode)")
      ->check(CLI::IsMember({"lockstep", "realtime"}));
  cli.add_option("--out", out_dir,
                 "write summary.json, summary.txt and ticks.csv into this directory (created)");
  cli.add_option("--summary-mode", summary_mode, "the \"mode\" field of summary.json")
      ->capture_default_str();
  cli.add_option("--startup-timeout-s", startup_timeout_s,
                 "tick 0: how long to wait for every robot's first torques")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cli.add_option("--retry-ms", retry_ms,
                 "lockstep: re-publish the poses of robots still missing this often")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cli.add_option("--recorder-wait-s", recorder_wait_s,
                 "a run recorder (convoy-record) is expected: after the last tick, wait this long "
                 "for its record summary (ticks written, gaps per robot) and put it into "
                 "summary.json; 0: no recorder")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cli.add_flag("--quiet,-q", quiet, "no progress lines on stderr");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = cli.exit(e);
    return code == 0 ? 0 : convoy::plant_app::kExitBadInput;
  }

  convoy::plant_app::PlantAppConfig config;
  try {
    config.scenario = convoy::scenario::LoadScenario(scenario_path);
  } catch (const std::exception& e) {
    std::cerr << "convoy-plant: " << e.what() << "\n";
    return convoy::plant_app::kExitBadInput;
  }
  const convoy::scenario::Scenario& scenario = config.scenario;
  config.plant = plant_name == "model" ? convoy::run::PlantKind::kModel
                                       : convoy::run::PlantKind::kBullet;
  config.mode = mode_name
                    ? (*mode_name == "realtime" ? convoy::scenario::PlantConfig::Mode::kRealTime
                                                : convoy::scenario::PlantConfig::Mode::kLockstep)
                    : scenario.plant.mode;
  config.domain_id = domain ? *domain : static_cast<std::uint32_t>(scenario.dds.domain_id);
  config.profiles_file = profiles_file;
  config.participant_profile = participant_profile             ? *participant_profile
                               : !scenario.dds.profile.empty() ? scenario.dds.profile
                                                               : std::string("convoy_default");
  config.out_dir = out_dir;
  config.summary_mode = summary_mode;
  config.startup_timeout_s = startup_timeout_s;
  config.retry_ms = retry_ms;
  config.recorder_wait_s = recorder_wait_s;
  config.quiet = quiet;

  std::optional<PlantApp> app;
  try {
    app.emplace(std::move(config));
  } catch (const std::exception& e) {
    std::cerr << "convoy-plant: " << e.what() << "\n";
    return convoy::plant_app::kExitBadInput;
  }
  g_app.store(&*app);
  InstallSignalHandlers();
  const int code = app->Run();
  g_app.store(nullptr);
  if (!app->error().empty()) std::cerr << "convoy-plant: " << app->error() << "\n";
  if (!quiet && !out_dir.empty() && code != convoy::plant_app::kExitRunFailed) {
    std::cerr << "convoy-plant: wrote " << out_dir << "/summary.json, summary.txt, ticks.csv\n";
  }
  return code;
}
