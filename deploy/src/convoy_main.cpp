// `convoy`: the command line of the convoy framework.
//   convoy sim SCENARIO --out DIR   run a scenario in one process (no DDS) and write its summary
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "convoy/deploy/run_summary.hpp"
#include "convoy/deploy/simulation.hpp"
#include "convoy/scenario/scenario.hpp"

namespace {

namespace fs = std::filesystem;
using convoy::deploy::PlantKind;

constexpr int kExitBadInput = 2;
constexpr int kExitRunFailed = 1;

struct SimCommand {
  std::string scenario_path;
  std::string out_dir;
  PlantKind plant = PlantKind::kModel;
  bool write_csv = true;
  bool quiet = false;
};

void AddSimCommand(CLI::App& app, SimCommand& sim) {
  CLI::App* cmd = app.add_subcommand(
      "sim",
      "Run a scenario in one process, without DDS: every robot runs the same agent core\n"
      "(observer + controller) as its agent process would, against the model plant of the\n"
      "paper's Eq. 2 (RK4, plant_substeps per control step) or the Bullet plant. Writes\n"
      "DIR/summary.json (the indices J per robot, see README) and DIR/ticks.csv (one row per\n"
      "robot per tick: true pose, reference, true error, torques, disturbance estimate), and\n"
      "prints the table of figures.");
  cmd->add_option("scenario", sim.scenario_path,
                  "scenario file (protobuf text, e.g. deploy/scenarios/paper-sim.pbtxt)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", sim.out_dir, "output directory (created if missing)")->required();
  const std::map<std::string, PlantKind> plants{{"model", PlantKind::kModel},
                                                {"bullet", PlantKind::kBullet}};
  cmd->add_option("--plant", sim.plant, "plant: model (Eq. 2) or bullet (rigid bodies)")
      ->transform(CLI::CheckedTransformer(plants, CLI::ignore_case))
      ->default_str("model");
  cmd->add_flag("!--no-csv", sim.write_csv, "do not write ticks.csv");
  cmd->add_flag("--quiet,-q", sim.quiet, "print no progress and no table");
}

int RunSim(const SimCommand& sim) {
  convoy::scenario::Scenario scenario;
  try {
    scenario = convoy::scenario::LoadScenario(sim.scenario_path);
  } catch (const std::exception& error) {
    std::cerr << "convoy sim: " << error.what() << "\n";
    return kExitBadInput;
  }
  const fs::path out_dir(sim.out_dir);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) {
    std::cerr << "convoy sim: cannot create output directory " << out_dir << ": " << ec.message()
              << "\n";
    return kExitBadInput;
  }
  try {
    std::unique_ptr<convoy::deploy::TickCsvWriter> csv;
    convoy::deploy::SimulationOptions options;
    options.plant = sim.plant;
    if (sim.write_csv) {
      csv = std::make_unique<convoy::deploy::TickCsvWriter>(out_dir / "ticks.csv");
      options.on_sample = [&csv](const convoy::deploy::TickSample& s) { csv->Write(s); };
    }
    const bool tty = isatty(STDERR_FILENO) != 0;
    if (!sim.quiet) {
      options.on_progress = [&scenario, tty](double sim_time_s, double wall_s) {
        std::fprintf(stderr, "%ssim t = %6.1f / %.1f s  (%.1fx real time)%s", tty ? "\r" : "",
                     sim_time_s, scenario.duration_s, sim_time_s / wall_s, tty ? "" : "\n");
      };
    }
    const convoy::deploy::RunSummary summary = convoy::deploy::RunSimulation(scenario, options);
    if (!sim.quiet && tty) std::fprintf(stderr, "\r%60s\r", "");
    if (csv) csv->Flush();
    convoy::deploy::WriteSummaryJson(summary, out_dir / "summary.json");
    if (!sim.quiet) {
      convoy::deploy::PrintSummaryTable(summary, std::cout);
      std::cout << "wrote " << (out_dir / "summary.json").string()
                << (csv ? " and " + (out_dir / "ticks.csv").string() : std::string()) << "\n";
    }
  } catch (const std::exception& error) {
    std::cerr << "convoy sim: " << error.what() << "\n";
    return kExitRunFailed;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "convoy: leader-follower formations of omnidirectional robots (GPIO observer + ADRC,\n"
      "Ramirez-Neria et al. 2023). Run `convoy <command> --help` for each command."};
  app.require_subcommand(1);
  SimCommand sim;
  AddSimCommand(app, sim);
  CLI11_PARSE(app, argc, argv);
  if (app.got_subcommand("sim")) return RunSim(sim);
  return kExitBadInput;
}
