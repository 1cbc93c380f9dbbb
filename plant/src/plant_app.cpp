#include "convoy/plant_app/plant_app.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>

#include "convoy/dds/realtime_scheduling.hpp"
#include "convoy/domain/dds_address.hpp"
#include "plant_loop.hpp"

namespace convoy::plant_app {
namespace {

using control::Vec3;
using domain::EventKind;

// Real time: the plant's tick above the agents' steps (agents: agent_app.cpp), both SCHED_FIFO
// where permitted (dds::EnterRealtimeScheduling).
constexpr int kRealtimePriority = 30;
// PlantStatus (the launcher's progress and sim-time faults, the supervisor's and the recorder's
// sim time) at most this often. Every tick, a fast lockstep run woke three processes per tick
// for it (3000 ticks/s with one robot).
constexpr auto kLockstepStatusPeriod = std::chrono::milliseconds(5);
constexpr auto kRealtimeStatusPeriod = std::chrono::milliseconds(100);

std::string JoinIds(const scenario::Scenario& scenario, const std::vector<std::size_t>& indices) {
  std::string out;
  for (std::size_t i : indices) {
    if (!out.empty()) out += ", ";
    out += std::to_string(scenario.robots[i].id);
  }
  return out;
}

}  // namespace

void PlantAppConfig::Validate() const {
  if (scenario.robots.empty()) {
    throw std::invalid_argument("plant: expected a scenario with at least 1 robot, got 0");
  }
  if (!(scenario.step_s > 0.0) || !std::isfinite(scenario.step_s)) {
    throw std::invalid_argument("plant: expected step_s > 0, got " +
                                std::to_string(scenario.step_s));
  }
  if (domain_id > static_cast<std::uint32_t>(domain::kMaxDdsDomainId)) {
    throw std::invalid_argument("plant: expected a DDS domain id in 0.." +
                                std::to_string(domain::kMaxDdsDomainId) + ", got " +
                                std::to_string(domain_id));
  }
  if (scenario.dds.ros2_names && !keystore.empty()) {
    throw std::invalid_argument(
        "plant: " + scenario.source_path +
        ": dds.ros2_names: the ROS 2 mirrors are not available on a secured convoy (its "
        "permissions grant no rt/ topics): run it without --secure, or without ros2_names");
  }
  if (!(startup_timeout_s > 0.0) || !std::isfinite(startup_timeout_s)) {
    throw std::invalid_argument("plant: expected a startup timeout > 0 s, got " +
                                std::to_string(startup_timeout_s));
  }
  if (!(retry_ms > 0.0) || !std::isfinite(retry_ms)) {
    throw std::invalid_argument("plant: expected a retry period > 0 ms, got " +
                                std::to_string(retry_ms));
  }
  if (!(scenario.plant.torque_timeout_ms > 0.0) ||
      !std::isfinite(scenario.plant.torque_timeout_ms)) {
    throw std::invalid_argument("plant: expected plant.torque_timeout_ms > 0, got " +
                                std::to_string(scenario.plant.torque_timeout_ms));
  }
  if (!(scenario.plant.lockstep_deadline_ms > 0.0)) {
    throw std::invalid_argument("plant: expected plant.lockstep_deadline_ms > 0, got " +
                                std::to_string(scenario.plant.lockstep_deadline_ms));
  }
  for (const scenario::RobotConfig& robot : scenario.robots) {
    if (robot.driver && mode != scenario::PlantConfig::Mode::kRealTime) {
      throw std::invalid_argument("plant: robot " + std::to_string(robot.id) +
                                  " has a motor driver: hardware in the loop needs the real-time "
                                  "mode (--mode realtime), got lockstep");
    }
    if (robot.driver && out_dir.empty()) {
      throw std::invalid_argument("plant: robot " + std::to_string(robot.id) +
                                  " has a motor driver: its simulated board is linked in the run "
                                  "directory, so --out is required");
    }
  }
  if (summary_mode.empty()) throw std::invalid_argument("plant: expected a summary mode, got ''");
  if (!(recorder_wait_s >= 0.0) || !std::isfinite(recorder_wait_s)) {
    throw std::invalid_argument("plant: expected a recorder wait >= 0 s, got " +
                                std::to_string(recorder_wait_s));
  }
  if (view_port < 0 || view_port > 65535) {
    throw std::invalid_argument("view_port: expected 0 (no view) or a TCP port up to 65535, got " +
                                std::to_string(view_port));
  }
  if (!(admission_wait_s >= 0.0) || !std::isfinite(admission_wait_s)) {
    throw std::invalid_argument("plant: expected an admission wait >= 0 s, got " +
                                std::to_string(admission_wait_s));
  }
  for (double hold_s : fault_hold_s) {
    if (!(hold_s >= 0.0) || !std::isfinite(hold_s)) {
      throw std::invalid_argument("plant: expected fault hold times >= 0 s, got " +
                                  std::to_string(hold_s));
    }
  }
}

PlantApp::PlantApp(PlantAppConfig config) : config_(std::move(config)) { config_.Validate(); }

PlantApp::~PlantApp() = default;

void PlantApp::Stop(int exit_code) noexcept {
  int expected = -1;
  stop_code_.compare_exchange_strong(expected,
                                     exit_code < 0 ? domain::ExitCode::kInterrupted : exit_code);
}

int PlantApp::Run() {
  if (ran_) {
    error_ = "PlantApp::Run called twice";
    return domain::ExitCode::kRunFailed;
  }
  ran_ = true;
  const scenario::Scenario& scenario = config_.scenario;
  const std::size_t n = scenario.robots.size();
  const double dt_s = scenario.step_s;
  const auto ticks = static_cast<std::uint64_t>(scenario.StepCount());
  misses_per_robot_.assign(n, 0);

  std::unique_ptr<Impl> impl;
  try {
    impl = std::make_unique<Impl>(config_);
    Impl& s = *impl;
    s.world = run::MakePlant(scenario, config_.plant);
    s.sensor.emplace(scenario.sensor, n, dt_s);
    s.poses.resize(n);
    s.answers.resize(n);
    s.tau.assign(n, Vec3::Zero());
    s.psi.assign(n, Vec3::Zero());
    s.held_tau.assign(n, Vec3::Zero());
    s.answered.assign(n, 0);
    s.out.assign(n, 0);
    s.retry_list.reserve(n);
    if (s.realtime) {
      s.periods_ms.reserve(ticks);
    } else {
      s.round_trips_us.reserve(ticks);
    }
    if (!config_.quiet) {
      s.progress = std::make_unique<run::ProgressLine>("convoy-plant:", scenario.duration_s,
                                                       [&s] { return s.misses().total(); });
      s.account.AddSink(*s.progress);
    }
    if (s.realtime) {
      // Before the participant: its threads (the torque readers') inherit the policy.
      const dds::RealtimeScheduling scheduling = dds::EnterRealtimeScheduling(kRealtimePriority);
      if (!config_.quiet || !scheduling.problem.empty()) {
        std::fprintf(stderr, "convoy-plant: real time: %s\n",
                     scheduling.Describe(kRealtimePriority).c_str());
      }
    }
    if (config_.view_port > 0) {
      std::vector<int> robot_ids;
      for (const scenario::RobotConfig& robot : scenario.robots) robot_ids.push_back(robot.id);
      s.view = std::make_unique<view::ConvoyView>(config_.view_address,
                                                  static_cast<std::uint16_t>(config_.view_port),
                                                  scenario.name, robot_ids);
      s.account.AddSink(*s.view);
      std::fprintf(stderr,
                   "convoy-plant: live view on http://%s:%d/ (Foxglove: open connection, "
                   "ws://%s:%d)\n",
                   config_.view_address.c_str(), config_.view_port, config_.view_address.c_str(),
                   config_.view_port);
    }
    s.edge =
        std::make_unique<PlantEdge>(config_, s.robots, s.mailbox, &ros2_subscriptions_matched_);
    if (std::any_of(scenario.robots.begin(), scenario.robots.end(),
                    [](const scenario::RobotConfig& robot) { return robot.driver.has_value(); })) {
      s.boards = std::make_unique<SimulatedBoards>(scenario, config_.out_dir);
      s.boards_origin = Clock::now();
    }
  } catch (const std::exception& e) {
    error_ = std::string("setting up: ") + e.what();
    return domain::ExitCode::kRunFailed;
  }
  Impl& s = *impl;
  // The outputs after the edge: a file that cannot be created is also an io_error event.
  if (!config_.out_dir.empty()) {
    try {
      std::filesystem::create_directories(config_.out_dir);
      s.csv = std::make_unique<run::TickCsvWriter>(config_.out_dir / "ticks.csv");
      s.account.AddSink(*s.csv);
    } catch (const std::exception& e) {
      s.IoError(0, e.what());
      error_ = s.io_error;
      s.edge->DeliverEvents(std::chrono::seconds(1));
      return domain::ExitCode::kRunFailed;
    }
  }

  const auto run_start = Clock::now();
  Clock::time_point first_step{};  // when tick 0 was answered (after discovery and startup)
  std::uint64_t k = 0;
  int result = domain::ExitCode::kOk;
  auto last_status = run_start;
  Clock::time_point previous_start{};
  std::vector<double> fault_holds = config_.fault_hold_s;
  std::sort(fault_holds.begin(), fault_holds.end());
  std::size_t next_hold = 0;  // fault_holds[next_hold]: the next sim time to hold at

  // The record comes from the plant's forwarded answers (PlantEdge::ForwardAnswers): the first
  // tick waits until the recorder's reader has matched, so that the run's first answers reach
  // it (transient-local covers the rest; with DDS Security the writer matches only once it
  // has the reader's crypto tokens, which only this side can see). Bounded: a recorder that
  // does not match is reported and the run goes on (summary.json then says what was recorded).
  if (s.edge->forwards_answers()) {
    const auto give_up =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(
                           std::chrono::duration<double>(config_.startup_timeout_s));
    while (stop_code_.load() < 0 && !s.edge->WaitForRecorder(std::chrono::milliseconds(100))) {
      if (Clock::now() >= give_up) {
        std::fprintf(stderr,
                     "convoy-plant: the recorder's answer reader did not match within %s: "
                     "running without it (the record may miss the start of the run)\n",
                     FormatSeconds(config_.startup_timeout_s).c_str());
        break;
      }
    }
  }

  for (; k < ticks; ++k) {
    if (stop_code_.load() >= 0) break;
    const double t_s = static_cast<double>(k) * dt_s;
    const std::int64_t stamp_ns = StampNs(t_s);

    if (!s.realtime || k == 0) {
      const Impl::WaitResult wait = s.LockstepTick(k, t_s, stamp_ns, stop_code_);
      if (wait == Impl::WaitResult::kStopped) break;
      if (wait == Impl::WaitResult::kStartupTimeout) {
        error_ = "no torques for tick 0 from robot(s) " + JoinIds(scenario, s.missing_at_startup) +
                 " within the startup timeout of " + FormatSeconds(config_.startup_timeout_s) +
                 " (are their agents running on DDS domain " + std::to_string(config_.domain_id) +
                 "?)";
        result = domain::ExitCode::kRunFailed;
        break;
      }
      if (k == 0 && config_.admission_wait_s > 0.0) s.AwaitAdmission(stop_code_);
      if (k == 0) first_step = Clock::now();
      if (s.realtime) {
        previous_start = Clock::now();
        s.StartRealtime(previous_start);
      }
    } else {
      // The world is at t_k: pose k goes out at once, and its answers have until tick k + 1 is
      // due to arrive; then the step over [t_k, t_k+1] applies them (as lockstep does).
      s.PublishRealtimePoses(k, stamp_ns);
      const std::uint64_t stalls = s.pacer->stalls();
      const auto start = s.AwaitRealtimeTick(k + 1, StampNs(t_s + dt_s));
      if (s.pacer->stalls() == stalls) {  // a stalled tick's period is the stall, counted apart
        s.periods_ms.push_back(
            std::chrono::duration<double, std::milli>(start - previous_start).count());
      }
      previous_start = start;
      s.RealtimeTick(k, t_s, stamp_ns, start);
    }
    s.AccountReceivedEvents();
    s.account.EndTick(t_s + dt_s);
    if (s.csv && !s.csv->ok()) {  // ticks.csv cannot be written (e.g. the disk is full): stop
      s.IoError(StampNs(t_s + dt_s), s.csv->error());
      ++k;  // this tick was stepped
      break;
    }

    const auto now = Clock::now();
    const double wall_s = std::chrono::duration<double>(now - first_step).count();
    const double rtf = wall_s > 0.0 ? static_cast<double>(k) * dt_s / wall_s : 0.0;
    if (now - last_status >= (s.realtime ? kRealtimeStatusPeriod : kLockstepStatusPeriod) ||
        k + 1 == ticks) {
      last_status = now;
      s.PublishStatus(k + 1, rtf, false);
    }
    if (!s.realtime && next_hold < fault_holds.size() && k + 1 < ticks) {
      // The launcher's clock is this status's stamp (LaunchRun::InjectFaults): the same test.
      const std::int64_t reached_ns = StampNs(static_cast<double>(k + 1) * dt_s);
      if (fault_holds[next_hold] <= static_cast<double>(reached_ns) * 1e-9) {
        s.AwaitFaultsApplied(k + 1, reached_ns, stop_code_);
        last_status = Clock::now();
        while (next_hold < fault_holds.size() &&
               fault_holds[next_hold] <= static_cast<double>(reached_ns) * 1e-9) {
          ++next_hold;
        }
      }
    }
  }
  ticks_done_ = k;
  s.edge->ForwardAnswers(Clock::now(), true);  // the last ticks' answers, for the record
  const auto end = Clock::now();
  const Clock::time_point wall_origin = first_step == Clock::time_point{} ? run_start : first_step;
  const double wall_s = std::chrono::duration<double>(end - wall_origin).count();
  const double rtf = wall_s > 0.0 && k > 0 ? static_cast<double>(k - 1) * dt_s / wall_s : 0.0;

  deadline_misses_ = s.misses().total();
  misses_per_robot_ = s.misses().deadline_misses();
  rejected_samples_ = s.mailbox.rejected_samples.load() + s.mailbox.unknown_samples.load();
  if (result != domain::ExitCode::kOk) return result;  // startup failure: no summary

  const int stop_code = stop_code_.load();
  const std::int64_t end_stamp_ns = StampNs(static_cast<double>(k) * dt_s);
  s.EndTorqueTimeouts(end_stamp_ns);
  if (!s.io_error.empty()) {
    s.Event(end_stamp_ns, EventKind::kPlantStopped, 0,
            "stopped after " + std::to_string(k) + " of " + std::to_string(ticks) +
                " ticks: " + s.io_error);
  } else if (stop_code >= 0 && k < ticks) {
    s.Event(end_stamp_ns, EventKind::kPlantStopped, 0,
            "stopped after " + std::to_string(k) + " of " + std::to_string(ticks) + " ticks");
  }
  const std::string stats = s.Stats(k, wall_s, rtf, run_start, wall_origin);
  s.Event(end_stamp_ns, s.realtime ? EventKind::kRealtimeStats : EventKind::kLockstepStats, 0,
          stats);
  if (!config_.quiet) {
    std::fprintf(stderr, "convoy-plant: %llu ticks in %.3f s; %s\n",
                 static_cast<unsigned long long>(k), wall_s, stats.c_str());
  }

  std::optional<domain::RecordingSummary> recording;
  if (config_.recorder_wait_s > 0.0 && stop_code >= 0) {
    s.Event(end_stamp_ns, EventKind::kRecordingUnreported, 0,
            "the plant was stopped: it did not wait for the recorder's summary");
  } else if (config_.recorder_wait_s > 0.0) {
    recording = s.AwaitRecording(k, rtf, end_stamp_ns, stop_code_);
  }
  s.AccountReceivedEvents();

  // Every output is tried (summary.json may still be written when ticks.csv was not); each
  // failure is an io_error event with its cause.
  std::vector<std::string> sink_errors;  // ticks.csv could not write what it held
  summary_ =
      s.account.Finish(static_cast<std::int64_t>(k), wall_s, std::move(recording), &sink_errors);
  for (const std::string& cause : sink_errors) s.IoError(end_stamp_ns, cause);
  if (!config_.out_dir.empty()) {
    try {
      run::WriteSummaryJson(summary_, config_.out_dir / "summary.json");
    } catch (const std::exception& e) {
      s.IoError(end_stamp_ns, e.what());
    }
    try {
      run::WriteSummaryTable(summary_, config_.out_dir / "summary.txt");
    } catch (const std::exception& e) {
      s.IoError(end_stamp_ns, e.what());
    }
  }
  if (!s.io_error.empty()) {
    error_ = s.io_error;
    result = domain::ExitCode::kRunFailed;
  }
  // The run is over (and the summary written): say so a few times, the status is best effort.
  for (int i = 0; i < 5; ++i) {
    s.PublishStatus(k, rtf, true);
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
  }
  if (result != domain::ExitCode::kOk) return result;
  return stop_code >= 0 ? stop_code : domain::ExitCode::kOk;
}

}  // namespace convoy::plant_app
