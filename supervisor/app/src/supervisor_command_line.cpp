#include "convoy/supervisor/supervisor_command_line.hpp"

#include <CLI/CLI.hpp>

#include "convoy/domain/exact_text.hpp"

namespace convoy::supervisor {

std::vector<std::string> SupervisorCommandLine::ToArgs() const {
  std::vector<std::string> args{"--scenario",          scenario_file,
                                "--startup-grace-s",   domain::ExactText(startup_grace_s),
                                "--rejoin-hold-s",     domain::ExactText(rejoin_hold_s),
                                "--recovery-window-s", domain::ExactText(recovery_window_s),
                                "--recovered-grace-s", domain::ExactText(recovered_grace_s)};
  if (standby) args.push_back("--standby");
  if (admit_after_run_start) args.push_back("--admit-after-run-start");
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
      ->check(convoy::dds::FiniteNonNegativeNumber());
  app.add_option("--rejoin-hold-s", command_line.rejoin_hold_s,
                 "a lost robot rejoins the formation once alive this long without being lost "
                 "again (0: at its first sign of life)")
      ->capture_default_str()
      ->check(convoy::dds::FiniteNonNegativeNumber());
  app.add_flag("--standby", command_line.standby,
               "run as the standby supervisor: follow the active (primary) supervisor's "
               "assignments without publishing anything; when its assignment writer loses "
               "liveliness (500 ms lease), take over within a second: a supervisor_takeover "
               "event, every robot's assignment at an epoch above any seen, then health, "
               "re-chaining and ctl commands. Assignment ownership strength 50 (primary 100)");
  app.add_flag("--admit-after-run-start", command_line.admit_after_run_start,
               "startup admission: until the convoy is admitted no robot is declared lost (a "
               "liveliness or deadline loss is a startup flap: no re-chain); it is admitted once "
               "every robot is alive and, with this flag, the plant's status says tick 0 was "
               "stepped; at the end of the startup grace at the latest");
  app.add_option("--recovery-window-s", command_line.recovery_window_s,
                 "a primary first listens this long (less once every robot's status arrived) "
                 "for the formation already on the bus (assignments, the agents' status) and "
                 "continues from it at the next epoch; 0: publish the scenario's at once")
      ->capture_default_str()
      ->check(convoy::dds::FiniteNonNegativeNumber());
  app.add_option("--recovered-grace-s", command_line.recovered_grace_s,
                 "after a recovery or a takeover, a robot of the formation with no status "
                 "within this time is lost")
      ->capture_default_str()
      ->check(convoy::dds::FinitePositiveNumber());
}

}  // namespace convoy::supervisor
