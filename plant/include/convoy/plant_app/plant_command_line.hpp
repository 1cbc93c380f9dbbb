#pragma once
// The command line `convoy launch` gives convoy-plant, as a struct: the launcher writes it with
// ToArgs(), the plant's main reads it with AddPlantCommandLine(), so the two cannot drift (a
// round-trip test holds them together). The options a launch leaves at their defaults
// (--retry-ms, --quiet) are the main's own.
#include <optional>
#include <string>
#include <vector>

#include "convoy/dds/dds_options.hpp"
#include "convoy/run/plant_setup.hpp"
#include "convoy/scenario/scenario.hpp"

namespace CLI {
class App;
}  // namespace CLI

namespace convoy::plant_app {

struct PlantCommandLine {
  std::string scenario_file;                        // --scenario (an existing file)
  run::PlantKind plant = run::PlantKind::kBullet;   // --plant bullet|model
  std::optional<scenario::PlantConfig::Mode> mode;  // --mode; empty: the scenario's plant.mode
  std::string out_dir;                  // --out: summary.json, summary.txt, ticks.csv; empty: none
  std::string summary_mode = "launch";  // --summary-mode: the "mode" field of summary.json
  double startup_timeout_s = 30.0;      // --startup-timeout-s: tick 0 waits this long for robots
  double recorder_wait_s = 0.0;         // --recorder-wait-s: after the last tick, for convoy-record
  double admission_wait_s = 0.0;        // --admission-wait-s: after tick 0, for the supervisor
  std::vector<double> fault_hold_s;     // --hold-at-s (repeated): lockstep holds for faults
  int view_port = 0;                    // --view-port: serve the live view there; 0: none
  std::string view_address = "127.0.0.1";  // --view-address
  dds::DdsOptions dds;                     // defaults: the scenario's dds.domain_id and dds.profile

  std::vector<std::string> ToArgs() const;
  bool operator==(const PlantCommandLine&) const = default;
};

// Registers the options above on `app`, bound to `command_line`, with their checks.
void AddPlantCommandLine(CLI::App& app, PlantCommandLine& command_line);

}  // namespace convoy::plant_app
