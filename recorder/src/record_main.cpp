// convoy-record: records a distributed run (poses, wheel torques with telemetry, assignments,
// run events) into a run record file (see convoy/recorder/recorder_app.hpp).
#include <CLI/CLI.hpp>
#include <atomic>
#include <exception>
#include <iostream>
#include <optional>
#include <string>

#include "convoy/dds/dds_options.hpp"
#include "convoy/dds/stop_signals.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/recorder/recorder_app.hpp"
#include "convoy/recorder/recorder_command_line.hpp"
#include "convoy/scenario/scenario.hpp"

int main(int argc, char** argv) {
  // First, before any DDS thread starts (they inherit its signal mask).
  const std::atomic<bool>& stop_requested = convoy::dds::StopOnSignals();
  using convoy::domain::ExitCode;
  CLI::App app{
      "convoy-record: subscribes to a convoy run on DDS (every robot's poses and wheel torques\n"
      "with the controller telemetry, assignments, run events, plant status) and writes a run\n"
      "record file: a Header from the scenario, one Tick per plant tick, Events, and a Footer\n"
      "with the ticks written and the gaps per robot (ticks without torques while assigned).\n"
      "Stops when the plant reports the run finished, or on SIGINT/SIGTERM (footer written,\n"
      "exit 0). Prints the gaps at exit."};
  convoy::recorder::RecorderCommandLine command_line;
  convoy::recorder::RecorderOptions options;
  convoy::recorder::AddRecorderCommandLine(app, command_line);
  app.add_option("--finish-grace-s", options.finish_grace_s,
                 "after the plant reported the run finished, keep recording this long")
      ->default_str("0.5")
      ->check(convoy::dds::FiniteNonNegativeNumber());
  app.add_option("--test-rejoin-after-s", options.test_rejoin_after_s)
      ->check(convoy::dds::FiniteNonNegativeNumber())
      ->group("");  // tests: rejoin once, as after a stuck secured handshake
  if (const std::optional<int> exit_code = convoy::dds::ParseCommandLine(app, argc, argv)) {
    return *exit_code;
  }
  const std::string& out_path = command_line.out_path;

  convoy::scenario::Scenario scenario;
  try {
    scenario = convoy::scenario::LoadScenario(command_line.scenario_file);
  } catch (const std::exception& error) {
    std::cerr << "convoy-record: " << error.what() << "\n";
    return ExitCode::kBadInput;
  }
  options.out_path = out_path;
  options.plant = command_line.plant;
  options.ready_file = command_line.ready_file;
  command_line.dds.Configure(options, scenario.dds.domain_id, scenario.dds.profile,
                             scenario.security.keystore);

  try {
    convoy::recorder::RecorderApp recorder(scenario, options);
    const convoy::recorder::RecorderResult result = recorder.Run(&stop_requested);
    std::cout << "convoy-record: wrote " << out_path << ": " << result.ticks_written << " ticks, "
              << result.events_written << " events"
              << (result.plant_finished ? "" : " (the plant did not report the end)") << "; "
              << result.answer_batches << " answer batches from the plant; "
              << result.duplicates_dropped << " duplicates and " << result.late_dropped
              << " late samples and " << result.duplicate_events_dropped
              << " repeated events dropped; " << result.rejoins
              << " rejoins; refused: " << result.beyond_the_plant_refused
              << " as ahead of the plant, " << result.rejected << " as invalid, "
              << result.inbox_dropped << " dropped with the inbox full\n"
              << convoy::recorder::FormatGaps(result.gaps_per_robot) << "\n"
              << (result.summary_acknowledged
                      ? "convoy-record: the plant acknowledged the record summary"
                      : "convoy-record: no plant acknowledged the record summary (summary.json "
                        "has no recording section unless a plant waited for it)")
              << std::endl;
    return ExitCode::kOk;
  } catch (const std::exception& error) {
    std::cerr << "convoy-record: " << error.what() << "\n";
    return ExitCode::kRunFailed;
  }
}
