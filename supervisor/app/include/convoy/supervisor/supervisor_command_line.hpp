#pragma once
// The command line `convoy launch` gives convoy-supervisor, as a struct: the launcher writes it
// with ToArgs(), the supervisor's main reads it with AddSupervisorCommandLine(), so the two
// cannot drift (a round-trip test holds them together).
#include <string>
#include <vector>

#include "convoy/dds/dds_options.hpp"

namespace CLI {
class App;
}  // namespace CLI

namespace convoy::supervisor {

struct SupervisorCommandLine {
  std::string scenario_file;       // --scenario
  double startup_grace_s = 10.0;   // --startup-grace-s: a robot silent this long is lost
  double rejoin_hold_s = 0.0;      // --rejoin-hold-s: alive this long before it rejoins
  bool standby = false;            // --standby: the standby supervisor (takes over on death)
  double recovery_window_s = 1.0;  // --recovery-window-s: listen for the formation on the bus
  double recovered_grace_s = 1.0;  // --recovered-grace-s: after recovery/takeover, silence -> lost
  bool admit_after_run_start = false;  // --admit-after-run-start: admission waits for tick 0
  dds::DdsOptions dds;                 // defaults: the scenario's dds.domain_id and dds.profile

  std::vector<std::string> ToArgs() const;
  bool operator==(const SupervisorCommandLine&) const = default;
};

// Registers the options above on `app`, bound to `command_line`, with their checks.
void AddSupervisorCommandLine(CLI::App& app, SupervisorCommandLine& command_line);

}  // namespace convoy::supervisor
