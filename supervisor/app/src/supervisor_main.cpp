// convoy-supervisor: formation assignments, liveliness watch, re-chaining and runtime commands
// for one convoy scenario (see convoy/supervisor/supervisor_app.hpp).
#include <CLI/CLI.hpp>
#include <atomic>
#include <exception>
#include <iostream>
#include <optional>
#include <string>

#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/scenario/scenario.hpp"
#include "convoy/supervisor/supervisor_app.hpp"
#include "convoy/supervisor/supervisor_command_line.hpp"

int main(int argc, char** argv) {
  // First, before any DDS thread starts (they inherit its signal mask).
  const std::atomic<bool>& stop_requested = convoy::dds::StopOnSignals();
  using convoy::domain::ExitCode;
  CLI::App app{
      "convoy-supervisor: publishes the formation assignments of a scenario (who follows whom,\n"
      "with which reference), watches the agents' status liveliness (MANUAL_BY_TOPIC) and\n"
      "deadlines, re-chains the convoy when a robot is lost or comes back, and executes\n"
      "`convoy ctl` commands. Logs one line per change on stdout, stamped with the sim time.\n"
      "A restarted supervisor continues from the formation on the bus (its epoch + 1); with\n"
      "--standby it stands by and takes over when the primary's assignments lose liveliness.\n"
      "SIGINT/SIGTERM: clean exit."};
  convoy::supervisor::SupervisorCommandLine command_line;
  convoy::supervisor::AddSupervisorCommandLine(app, command_line);
  if (const std::optional<int> exit_code = convoy::dds::ParseCommandLine(app, argc, argv)) {
    return *exit_code;
  }

  convoy::scenario::Scenario scenario;
  try {
    scenario = convoy::scenario::LoadScenario(command_line.scenario_file);
  } catch (const std::exception& error) {
    std::cerr << "convoy-supervisor: " << error.what() << "\n";
    return ExitCode::kBadInput;
  }
  convoy::supervisor::SupervisorOptions options;
  command_line.dds.Configure(options, scenario.dds.domain_id, scenario.dds.profile,
                             scenario.security.keystore);
  // As the agents do with their robot file: a scenario that says dds.discovery SERVER makes the
  // supervisor a client of its discovery server (a base station's service, no launcher).
  if (options.discovery_server.empty() &&
      scenario.dds.discovery == convoy::scenario::DdsConfig::Discovery::kServer) {
    options.discovery_server = scenario.dds.discovery_server;
  }
  options.startup_grace_s = command_line.startup_grace_s;
  options.rejoin_hold_s = command_line.rejoin_hold_s;
  options.standby = command_line.standby;
  // The standby has an identity of its own (a keystore grants each supervisor separately).
  if (options.standby) options.participant_name = "convoy-supervisor-standby";
  options.recovery_window_s = command_line.recovery_window_s;
  options.recovered_grace_s = command_line.recovered_grace_s;
  options.admit_after_run_start = command_line.admit_after_run_start;

  try {
    convoy::supervisor::SupervisorApp supervisor(scenario, options, std::cout);
    return supervisor.Run(&stop_requested);
  } catch (const std::exception& error) {
    std::cerr << "convoy-supervisor: " << error.what() << "\n";
    return ExitCode::kRunFailed;
  }
}
