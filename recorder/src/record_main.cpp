// convoy-record: records a distributed run (poses, wheel torques with telemetry, assignments,
// run events) into a run record file (see convoy/recorder/recorder_app.hpp).
#include <CLI/CLI.hpp>
#include <atomic>

#include <cstdint>
#include <exception>
#include <iostream>
#include <optional>
#include <string>

#include "convoy/dds/stop_signals.hpp"
#include "convoy/dds/topics.hpp"
#include "convoy/recorder/recorder_app.hpp"
#include "convoy/scenario/scenario.hpp"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitBadInput = 2;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "convoy-record: subscribes to a convoy run on DDS (every robot's poses and wheel torques\n"
      "with the controller telemetry, assignments, run events, plant status) and writes a run\n"
      "record file: a Header from the scenario, one Tick per plant tick, Events, and a Footer\n"
      "with the ticks written and the gaps per robot (ticks without torques while assigned).\n"
      "Stops when the plant reports the run finished, or on SIGINT/SIGTERM (footer written,\n"
      "exit 0). Prints the gaps at exit."};
  std::string scenario_path;
  std::optional<std::uint32_t> domain_id;
  convoy::recorder::RecorderOptions options;
  std::string out_path;
  app.add_option("--scenario", scenario_path, "scenario file (protobuf text)")->required();
  app.add_option("--out", out_path, "the record file to write (e.g. DIR/run.record)")->required();
  app.add_option("--domain", domain_id, "DDS domain id (default: the scenario's dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--profiles-file", options.profiles_file,
                 "Fast DDS XML profiles (default: $CONVOY_DDS_PROFILES_FILE, else the convoy "
                 "profiles of the source tree or installation)");
  app.add_option("--participant-profile", options.participant_profile,
                 "participant profile name in the profiles file (default: the scenario's "
                 "dds.profile if set, else convoy_default)")
      ->default_str(convoy::dds::kDefaultParticipantProfile);
  app.add_option("--plant", options.plant, "the plant of the run, for the header")
      ->check(CLI::IsMember({"model", "bullet", "unknown"}))
      ->default_str("unknown");
  app.add_option("--ready-file", options.ready_file,
                 "create this (empty) file once a torque writer per robot (every agent) is "
                 "matched");
  app.add_option("--finish-grace-s", options.finish_grace_s,
                 "after the plant reported the run finished, keep recording this long")
      ->default_str("0.5")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  options.out_path = out_path;

  convoy::scenario::Scenario scenario;
  try {
    scenario = convoy::scenario::LoadScenario(scenario_path);
  } catch (const std::exception& error) {
    std::cerr << "convoy-record: " << error.what() << "\n";
    return kExitBadInput;
  }
  options.domain_id = domain_id.value_or(static_cast<std::uint32_t>(scenario.dds.domain_id));
  if (app.count("--participant-profile") == 0) {
    options.participant_profile = scenario.dds.profile.empty()
                                      ? std::string(convoy::dds::kDefaultParticipantProfile)
                                      : scenario.dds.profile;
  }

  const std::atomic<bool>& stop_requested = convoy::dds::StopOnSignals();
  try {
    convoy::recorder::RecorderApp recorder(scenario, options);
    const convoy::recorder::RecorderResult result = recorder.Run(&stop_requested);
    std::cout << "convoy-record: wrote " << out_path << ": " << result.ticks_written << " ticks, "
              << result.events_written << " events"
              << (result.plant_finished ? "" : " (the plant did not report the end)") << "; "
              << result.duplicates_dropped << " duplicates and " << result.late_dropped
              << " late samples dropped\n"
              << convoy::recorder::FormatGaps(result.gaps_per_robot) << "\n"
              << (result.summary_acknowledged
                      ? "convoy-record: the plant acknowledged the record summary"
                      : "convoy-record: no plant acknowledged the record summary (summary.json "
                        "has no recording section unless a plant waited for it)")
              << std::endl;
    return kExitOk;
  } catch (const std::exception& error) {
    std::cerr << "convoy-record: " << error.what() << "\n";
    return kExitFailed;
  }
}
