#pragma once
// The command line `convoy launch` gives convoy-record, as a struct: the launcher writes it with
// ToArgs(), the recorder's main reads it with AddRecorderCommandLine(), so the two cannot drift
// (a round-trip test holds them together). The option a launch leaves at its default
// (--finish-grace-s) is the main's own.
#include <string>
#include <vector>

#include "convoy/dds/dds_options.hpp"

namespace CLI {
class App;
}  // namespace CLI

namespace convoy::recorder {

struct RecorderCommandLine {
  std::string scenario_file;      // --scenario
  std::string out_path;           // --out: the record file (e.g. DIR/run.record)
  std::string plant = "unknown";  // --plant model|bullet|unknown: for the record's header
  std::string ready_file;         // --ready-file: created once every agent's torques are matched
  dds::DdsOptions dds;            // defaults: the scenario's dds.domain_id and dds.profile

  std::vector<std::string> ToArgs() const;
  bool operator==(const RecorderCommandLine&) const = default;
};

// Registers the options above on `app`, bound to `command_line`, with their checks.
void AddRecorderCommandLine(CLI::App& app, RecorderCommandLine& command_line);

}  // namespace convoy::recorder
