// `convoy-plant`: the plant process of a convoy run (see plant_app.hpp and --help).
#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdio>
#include <exception>
#include <iostream>
#include <optional>
#include <string>

#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/plant_app/plant_app.hpp"
#include "convoy/plant_app/plant_command_line.hpp"
#include "convoy/scenario/scenario.hpp"

namespace {

using convoy::domain::ExitCode;
using convoy::plant_app::PlantApp;

std::atomic<PlantApp*> g_app{nullptr};

// Called by the stop-signal watcher (convoy::dds::CallOnStopSignal); only an atomic store.
void OnStopSignal(int signal_number) {
  PlantApp* app = g_app.load();
  if (app != nullptr) app->Stop(128 + signal_number);
}

}  // namespace

int main(int argc, char** argv) {
  // First, before any DDS thread starts (they inherit its signal mask).
  convoy::dds::StopOnSignals();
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
      "'deadline_miss' marks the first miss of each streak); silent for\n"
      "plant.torque_timeout_ms of sim time, its wheels are braked as in real time (below).\n"
      "Tick 0 waits up to\n"
      "--startup-timeout-s for every robot instead (discovery, agents starting): if one never\n"
      "answers, convoy-plant exits 1 naming it. Ticks 1..10 (the warm-up) wait at least 2 s.\n"
      "Real time: a tick every step_s of wall clock (an absolute schedule), with the latest\n"
      "torques of each robot (zero-order hold); torques older than tick k-1 count as a deadline\n"
      "miss. A robot whose latest torques arrived more than plant.torque_timeout_ms ago (default\n"
      "100) has its wheels braked (at up to full torque), as its motor board would, until new\n"
      "ones arrive (RunEvent\n"
      "'torque_timeout', one per episode). If the plant itself stalls (wakes more than 5 periods\n"
      "late, e.g. SIGSTOP), it resumes from now instead of fast-forwarding (RunEvent\n"
      "'plant_stall' with the lost wall time). Reports the real-time factor, the tick period\n"
      "p50/p99 and the stalls (RunEvent 'realtime_stats').\n"
      "\n"
      "The run's figures (the indices J, as `convoy sim`) come from the true poses and the\n"
      "controller telemetry sent with the torques. With --out DIR it writes DIR/summary.json,\n"
      "DIR/summary.txt (the printed table) and DIR/ticks.csv, with every RunEvent received\n"
      "(convoy/event) in the summary. Progress: convoy/plant_status.\n"
      "\n"
      "An output that cannot be written (ticks.csv, summary.json, summary.txt; e.g. a full\n"
      "disk) ends the run: the file and the cause on stderr and in a RunEvent 'io_error'.\n"
      "\n"
      "Exit codes: 0 done; 1 run failed (DDS setup, startup timeout, output not written);\n"
      "2 bad scenario or command line; 130 / 143 on SIGINT / SIGTERM: it stops after the\n"
      "current tick and still writes the summary of the ticks done so far."};
  convoy::plant_app::PlantCommandLine command_line;
  double retry_ms = 20.0;
  bool quiet = false;
  convoy::plant_app::AddPlantCommandLine(cli, command_line);
  cli.add_option("--retry-ms", retry_ms,
                 "lockstep: re-publish the poses of robots still missing this often")
      ->check(convoy::dds::FinitePositiveNumber())
      ->capture_default_str();
  cli.add_flag("--quiet,-q", quiet, "no progress lines on stderr");
  if (const std::optional<int> exit_code = convoy::dds::ParseCommandLine(cli, argc, argv)) {
    return *exit_code;
  }

  convoy::plant_app::PlantAppConfig config;
  try {
    config.scenario = convoy::scenario::LoadScenario(command_line.scenario_file);
  } catch (const std::exception& e) {
    std::cerr << "convoy-plant: " << e.what() << "\n";
    return ExitCode::kBadInput;
  }
  const convoy::scenario::Scenario& scenario = config.scenario;
  config.plant = command_line.plant;
  config.mode = command_line.mode.value_or(scenario.plant.mode);
  command_line.dds.Configure(config, scenario.dds.domain_id, scenario.dds.profile,
                             scenario.security.keystore);
  config.out_dir = command_line.out_dir;
  config.summary_mode = command_line.summary_mode;
  config.startup_timeout_s = command_line.startup_timeout_s;
  config.retry_ms = retry_ms;
  config.recorder_wait_s = command_line.recorder_wait_s;
  config.admission_wait_s = command_line.admission_wait_s;
  config.fault_hold_s = command_line.fault_hold_s;
  config.view_port = command_line.view_port;
  config.view_address = command_line.view_address;
  config.quiet = quiet;

  std::optional<PlantApp> app;
  try {
    app.emplace(std::move(config));
  } catch (const std::exception& e) {
    std::cerr << "convoy-plant: " << e.what() << "\n";
    return ExitCode::kBadInput;
  }
  g_app.store(&*app);
  convoy::dds::CallOnStopSignal(OnStopSignal);
  const int code = app->Run();
  convoy::dds::CallOnStopSignal(nullptr);
  g_app.store(nullptr);
  if (!app->error().empty()) std::cerr << "convoy-plant: " << app->error() << "\n";
  if (!quiet && !command_line.out_dir.empty() && code != ExitCode::kRunFailed) {
    std::cerr << "convoy-plant: wrote " << command_line.out_dir
              << "/summary.json, summary.txt, ticks.csv\n";
  }
  return code;
}
