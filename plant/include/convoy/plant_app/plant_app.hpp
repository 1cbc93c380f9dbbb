#pragma once
// The plant process (`convoy-plant`): the true physics of a scenario on DDS. It publishes every
// robot's measured pose for tick k, waits for the agents' wheel torques of tick k (lockstep) or
// applies the latest torques on a wall-clock period (real time), steps the plant, and accounts
// for the run from the true state and the agents' answers with run::RunAccount, as `convoy sim`
// does. Writes summary.json, summary.txt and ticks.csv.
//
// Real time under faults: the board-side torque timeout (scenario plant.torque_timeout_ms: a
// robot without fresh torques coasts on zero torque; one torque_timeout event per episode) and
// the plant's own stalls (RealtimePacer: it resumes from now; one plant_stall event). Lockstep
// waits for every robot that is not ROLE_OUT per its latest assignment: a robot the supervisor
// declared lost is waited for at most until that assignment arrives (each tick at most the
// deadline before), and again from the assignment that brings it back.
// An output that cannot be written ends the run with kRunFailed: error() names the file and the
// errno text, which is also an io_error event (summary.json is still tried).
//
// Thin DDS edge (src/plant_edge.hpp): DDS callbacks only validate samples and copy them into a
// mailbox under a mutex and notify a condition variable; the loop waits on that condition
// variable with a timeout, never on DDS.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "convoy/domain/event_repeats.hpp"
#include "convoy/domain/exit_code.hpp"
#include "convoy/run/plant_setup.hpp"
#include "convoy/run/run_summary.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::plant_app {

// Other processes' events the plant keeps for summary.json at most (the recorder writes them
// into the run record); more are refused and counted (events_refused in the stats line), though
// what the plant acts on (an admission, a recorder's death, applied faults) still takes effect.
// On plain DDS anyone may write events: this bounds the memory a flood of them takes. As many
// as the plant's repeat filter remembers, so that no event kept is forgotten there and kept again.
inline constexpr std::size_t kMaxReceivedEvents = domain::EventRepeats::kDefaultCapacity;

// Run()'s and convoy-plant's exit codes are every process's (domain::ExitCode,
// convoy/domain/exit_code.hpp). kRunFailed: DDS setup, startup timeout, output not written;
// kBadInput: bad scenario or command line; kInterrupted (128 + SIGINT): Stop()'s default.

struct PlantAppConfig {
  scenario::Scenario scenario;  // validated at load (scenario::LoadScenario)
  run::PlantKind plant = run::PlantKind::kBullet;
  scenario::PlantConfig::Mode mode = scenario::PlantConfig::Mode::kLockstep;
  std::uint32_t domain_id = 0;
  std::string profiles_file;  // empty: convoy::dds::ResolveProfilesFile()
  std::string participant_profile = "convoy_default";
  std::string participant_name = "convoy-plant";
  std::string discovery_server;  // "host:port": a discovery-server client
  std::string keystore;          // DDS Security keystore (`convoy security init`); empty: plain DDS
  bool host_local_user_data = false;    // --host-local (dds::ParticipantConfig)
  std::filesystem::path out_dir;        // empty: write no files
  std::string summary_mode = "launch";  // RunSummary::mode
  double startup_timeout_s = 30.0;      // tick 0: wait this long for every robot that is not out
  double retry_ms = 20.0;               // lockstep: re-publish missing robots' poses this often
  bool quiet = false;                   // no progress/table on stdout/stderr
  // > 0: a run recorder (convoy-record) is expected. After the last tick the plant waits up to
  // this long for its msg::RecordSummary and puts it into the summary ("recording"); without
  // one the summary says so in an event. 0: no recorder is expected (the summary has none).
  double recorder_wait_s = 0.0;
  // > 0: a supervisor with startup admission runs (convoy launch). After tick 0 the plant holds
  // the convoy (tick 0's poses again, its status says tick 0 stepped) until the supervisor's
  // convoy_admitted event, at most this long. 0: it goes on at once.
  double admission_wait_s = 0.0;
  // Lockstep: sim times of scripted faults (convoy launch applies them). The first tick that
  // reaches one is held (its status says so, its poses are re-sent) until the launcher's
  // faults_applied event for that time, at most 10 s (plant_loop.cpp): a fault lands on the tick
  // it names however fast sim time runs. Empty: no hold. Real time ignores them.
  std::vector<double> fault_hold_s;
  // > 0: serve the live view (convoy::view::ConvoyView: the Foxglove WebSocket protocol and the
  // built-in page) on view_address:view_port while the run goes. 0: no view.
  int view_port = 0;
  std::string view_address = "127.0.0.1";

  // Throws std::invalid_argument ("expected X, got Y").
  void Validate() const;
};

class PlantApp {
 public:
  explicit PlantApp(PlantAppConfig config);  // validates the config (std::invalid_argument)
  ~PlantApp();
  PlantApp(const PlantApp&) = delete;
  PlantApp& operator=(const PlantApp&) = delete;

  // Sets up DDS, runs the whole scenario, writes the outputs. Returns domain::ExitCode::kOk,
  // domain::ExitCode::kRunFailed (see error()), or the code given to Stop() when stopped early (the
  // summary then holds the ticks done so far and is still written). Call once.
  int Run();
  // Asks Run() to stop after the current tick and return `exit_code`. Thread-safe and
  // async-signal-safe (stores into a lock-free atomic); Run() notices it within retry_ms.
  void Stop(int exit_code = domain::ExitCode::kInterrupted) noexcept;
  // Thread-safe, while Run() goes: the subscriptions the ROS 2 mirrors (dds.ros2_names) have
  // matched, summed over their writers (two per robot). The mirrors are volatile: a ROS 2 node
  // sees what is written once the plant's writer, not only its own reader, has matched.
  int ros2_subscriptions_matched() const { return ros2_subscriptions_matched_.load(); }

  // After Run():
  const run::RunSummary& summary() const { return summary_; }
  const std::string& error() const { return error_; }  // why Run() failed
  std::uint64_t ticks_done() const { return ticks_done_; }
  std::uint64_t deadline_misses() const { return deadline_misses_; }
  // Per robot, scenario file order.
  const std::vector<std::uint64_t>& deadline_misses_per_robot() const { return misses_per_robot_; }
  // Torque samples rejected for non-finite values, and samples of unknown robots.
  std::uint64_t rejected_samples() const { return rejected_samples_; }

 private:
  struct Impl;

  PlantAppConfig config_;
  std::atomic<int> stop_code_{-1};  // -1: keep running
  static_assert(std::atomic<int>::is_always_lock_free);
  std::atomic<int> ros2_subscriptions_matched_{0};
  run::RunSummary summary_;
  std::string error_;
  std::uint64_t ticks_done_ = 0, deadline_misses_ = 0, rejected_samples_ = 0;
  std::vector<std::uint64_t> misses_per_robot_;
  bool ran_ = false;
};

}  // namespace convoy::plant_app
