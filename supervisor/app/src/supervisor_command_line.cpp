#include "convoy/supervisor/supervisor_command_line.hpp"

#include <CLI/CLI.hpp>

#include "convoy/domain/exact_text.hpp"

namespace convoy::supervisor {

std::vector<std::string> SupervisorCommandLine::ToArgs() const {
  std::vector<std::string> args{"--scenario",        scenario_file,
                                "--startup-grace-s", domain::ExactText(startup_grace_s),
                                "--rejoin-hold-s",   domain::ExactText(rejoin_hold_s)};
  dds.AppendArgs(args);
  return args;
}

void AddSupervisorCommandLine(CLI::App& app, SupervisorCommandLine& command_line) {
  app.add_option("--scenario", command_line.scenario_file, "scenario file (protobuf text)")
      ->required();
  dds::AddDdsOptions(app, command_line.dds);
  app.add_option("--startup-grace-s", command_line.startup_grace_s,
                 "a robot with no status within this time of start is marked lost")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--rejoin-hold-s", command_line.rejoin_hold_s,
                 "a lost robot rejoins the formation once alive this long without being lost "
                 "again (0: at its first sign of life)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
}

}  // namespace convoy::supervisor
