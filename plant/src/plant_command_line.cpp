#include "convoy/plant_app/plant_command_line.hpp"

#include <CLI/CLI.hpp>
#include <map>

#include "convoy/domain/exact_text.hpp"

namespace convoy::plant_app {
namespace {

using Mode = scenario::PlantConfig::Mode;

const char* ModeText(Mode mode) { return mode == Mode::kRealTime ? "realtime" : "lockstep"; }

}  // namespace

std::vector<std::string> PlantCommandLine::ToArgs() const {
  std::vector<std::string> args{"--scenario",
                                scenario_file,
                                "--plant",
                                run::ToString(plant),
                                "--summary-mode",
                                summary_mode,
                                "--startup-timeout-s",
                                domain::ExactText(startup_timeout_s),
                                "--recorder-wait-s",
                                domain::ExactText(recorder_wait_s),
                                "--admission-wait-s",
                                domain::ExactText(admission_wait_s)};
  if (view_port > 0) {
    args.insert(args.end(),
                {"--view-port", std::to_string(view_port), "--view-address", view_address});
  }
  for (double hold_s : fault_hold_s) {
    args.insert(args.end(), {"--hold-at-s", domain::ExactText(hold_s)});
  }
  if (!out_dir.empty()) args.insert(args.end(), {"--out", out_dir});
  if (mode) args.insert(args.end(), {"--mode", ModeText(*mode)});
  dds.AppendArgs(args);
  return args;
}

void AddPlantCommandLine(CLI::App& app, PlantCommandLine& command_line) {
  app.add_option("--scenario", command_line.scenario_file, "scenario file (protobuf text)")
      ->required()
      ->check(CLI::ExistingFile);
  dds::AddDdsOptions(app, command_line.dds);
  const std::map<std::string, run::PlantKind> plants{{"bullet", run::PlantKind::kBullet},
                                                     {"model", run::PlantKind::kModel}};
  app.add_option("--plant", command_line.plant,
                 "plant: bullet (rigid bodies) or model (Eq. 2, RK4)")
      ->transform(CLI::CheckedTransformer(plants))
      ->default_str(run::ToString(command_line.plant));
  const std::map<std::string, Mode> modes{{"lockstep", Mode::kLockstep},
                                          {"realtime", Mode::kRealTime}};
  app.add_option("--mode", command_line.mode,
                 "lockstep or realtime (default: the scenario's plant.mode)")
      ->transform(CLI::CheckedTransformer(modes));
  app.add_option("--out", command_line.out_dir,
                 "write summary.json, summary.txt and ticks.csv into this directory (created)");
  app.add_option("--summary-mode", command_line.summary_mode, "the \"mode\" field of summary.json")
      ->capture_default_str();
  app.add_option("--startup-timeout-s", command_line.startup_timeout_s,
                 "tick 0: how long to wait for every robot's first torques")
      ->check(convoy::dds::FinitePositiveNumber())
      ->capture_default_str();
  app.add_option("--recorder-wait-s", command_line.recorder_wait_s,
                 "a run recorder (convoy-record) is expected: after the last tick, wait this long "
                 "for its record summary (ticks written, gaps per robot) and put it into "
                 "summary.json; 0: no recorder")
      ->check(convoy::dds::FiniteNonNegativeNumber())
      ->capture_default_str();
  app.add_option("--admission-wait-s", command_line.admission_wait_s,
                 "a supervisor with startup admission is expected: after tick 0, hold the convoy "
                 "until its convoy_admitted event, at most this long; 0: go on at once")
      ->check(convoy::dds::FiniteNonNegativeNumber())
      ->capture_default_str();
  app.add_option("--hold-at-s", command_line.fault_hold_s,
                 "lockstep: a scripted fault's sim time (repeat for each). The first tick to "
                 "reach it is held until a faults_applied event for that time arrives (convoy "
                 "launch writes one once it has applied the faults due), at most 10 s")
      ->check(convoy::dds::FiniteNonNegativeNumber());
  app.add_option("--view-port", command_line.view_port,
                 "serve the live view on this TCP port while the run goes (the Foxglove "
                 "WebSocket protocol and a built-in page, docs/view.md); 0: no view")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  app.add_option("--view-address", command_line.view_address,
                 "the address the live view listens on (0.0.0.0: every interface)")
      ->check(CLI::ValidIPV4)
      ->capture_default_str();
}

}  // namespace convoy::plant_app
