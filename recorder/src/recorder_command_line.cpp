#include "convoy/recorder/recorder_command_line.hpp"

#include <CLI/CLI.hpp>

namespace convoy::recorder {

std::vector<std::string> RecorderCommandLine::ToArgs() const {
  std::vector<std::string> args{"--scenario", scenario_file, "--out", out_path, "--plant", plant};
  if (!ready_file.empty()) args.insert(args.end(), {"--ready-file", ready_file});
  dds.AppendArgs(args);
  return args;
}

void AddRecorderCommandLine(CLI::App& app, RecorderCommandLine& command_line) {
  app.add_option("--scenario", command_line.scenario_file, "scenario file (protobuf text)")
      ->required();
  app.add_option("--out", command_line.out_path, "the record file to write (e.g. DIR/run.record)")
      ->required();
  dds::AddDdsOptions(app, command_line.dds);
  app.add_option("--plant", command_line.plant, "the plant of the run, for the header")
      ->check(CLI::IsMember({"model", "bullet", "unknown"}))
      ->capture_default_str();
  app.add_option("--ready-file", command_line.ready_file,
                 "create this (empty) file once a torque writer per robot (every agent) is "
                 "matched");
}

}  // namespace convoy::recorder
