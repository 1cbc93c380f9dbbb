#include "convoy/plant_app/plant_app.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include "convoy/control/types.hpp"
#include "convoy/convert/wire.hpp"
#include "convoy/physics/plant.hpp"
#include "convoy/plant_app/miss_counter.hpp"
#include "convoy/run/run_account.hpp"
#include "convoy/run/tick_csv.hpp"
#include "plant_edge.hpp"

namespace convoy::plant_app {

namespace {

using Clock = std::chrono::steady_clock;
using control::Vec3;
using domain::EventKind;
// Lockstep: while a tick is outstanding, every robot's pose of it is re-sent this often (the
// agents that answered already answer again from their cache). Otherwise an agent that answered
// sees its pose feed go stale (convoy-agent --stale-ms, 500 ms by default) and brakes into safe
// stop merely because the plant waits for a slow robot: lockstep_deadline_ms may be longer than
// that, and a single slow agent then put the whole convoy into safe stop.
constexpr auto kPoseKeepAlive = std::chrono::milliseconds(100);

std::int64_t StampNs(double t_s) { return std::llround(t_s * 1e9); }

std::string JoinIds(const scenario::Scenario& scenario, const std::vector<std::size_t>& indices) {
  std::string out;
  for (std::size_t i : indices) {
    if (!out.empty()) out += ", ";
    out += std::to_string(scenario.robots[i].id);
  }
  return out;
}

std::string FormatSeconds(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g s", s);
  return buffer;
}

double Percentile(std::vector<double> values, double fraction) {
  if (values.empty()) return 0.0;
  const auto rank = static_cast<std::size_t>(
      std::min<double>(static_cast<double>(values.size() - 1),
                       std::ceil(fraction * static_cast<double>(values.size())) - 1.0));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(rank),
                   values.end());
  return values[rank];
}

std::set<int> RobotIds(const scenario::Scenario& scenario) {
  std::set<int> ids;
  for (const scenario::RobotConfig& robot : scenario.robots) ids.insert(robot.id);
  return ids;
}

LockstepScheduler::Config SchedulerConfig(const PlantAppConfig& config) {
  auto duration = [](double ms) {
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(ms));
  };
  return {config.scenario.robots.size(), duration(config.scenario.plant.lockstep_deadline_ms),
          duration(config.retry_ms), duration(1e3 * config.startup_timeout_s)};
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
  if (domain_id > 232) {
    throw std::invalid_argument("plant: expected a DDS domain id in 0..232, got " +
                                std::to_string(domain_id));
  }
  if (!(startup_timeout_s > 0.0) || !std::isfinite(startup_timeout_s)) {
    throw std::invalid_argument("plant: expected a startup timeout > 0 s, got " +
                                std::to_string(startup_timeout_s));
  }
  if (!(retry_ms > 0.0) || !std::isfinite(retry_ms)) {
    throw std::invalid_argument("plant: expected a retry period > 0 ms, got " +
                                std::to_string(retry_ms));
  }
  if (!(scenario.plant.lockstep_deadline_ms > 0.0)) {
    throw std::invalid_argument("plant: expected plant.lockstep_deadline_ms > 0, got " +
                                std::to_string(scenario.plant.lockstep_deadline_ms));
  }
  if (summary_mode.empty()) throw std::invalid_argument("plant: expected a summary mode, got ''");
  if (!(recorder_wait_s >= 0.0) || !std::isfinite(recorder_wait_s)) {
    throw std::invalid_argument("plant: expected a recorder wait >= 0 s, got " +
                                std::to_string(recorder_wait_s));
  }
}

// Everything of one run: the loop's state, the mailbox the DDS callbacks fill, and the edge
// (destroyed first, so no callback runs into a half-destroyed object).
struct PlantApp::Impl {
  explicit Impl(const PlantAppConfig& config_in)
      : config(config_in),
        scenario(config_in.scenario),
        n(scenario.robots.size()),
        realtime(config_in.mode == scenario::PlantConfig::Mode::kRealTime),
        robots(scenario),
        mailbox(n, SchedulerConfig(config_in)),
        account(scenario, config_in.summary_mode, run::ToString(config_in.plant)),
        lockstep_misses(n),
        realtime_misses(n) {
    for (std::size_t i = 0; i < n; ++i) {
      if (scenario.robots[i].leader_id) {
        mailbox.retry_leader[i] = robots.Of(*scenario.robots[i].leader_id);
      }
    }
  }

  // The misses of the loop in use: the real-time loop counts its own after the startup tick
  // (tick 0 is a lockstep tick, where running out of time is a failure, not a miss).
  const MissCounter& misses() const { return realtime ? realtime_misses : lockstep_misses; }

  // Robot i's answer of the tick at t_s, for the run's figures (true poses) and ticks.csv.
  void Account(std::size_t i, double t_s, const domain::TorqueAnswer& answer) {
    std::size_t leader = i;
    if (answer.role == domain::Role::kFollower) {
      leader = robots.Of(answer.leader_id);
      if (leader == kNoRobot) {  // a leader the plant does not know: no figures for this tick
        ++unknown_leader_ticks;
        return;
      }
    }
    account.AddStep(t_s, scenario.step_s, i, answer, world->state(i).q, world->state(leader).q);
  }

  // Publishes and accounts for one of the plant's own events (rare: allocation is fine).
  void Event(std::int64_t stamp_ns, EventKind kind, int robot_id, const std::string& detail) {
    const domain::RunEvent event{static_cast<double>(stamp_ns) / 1e9, kind, robot_id, detail};
    edge->WriteEvent(event);
    account.AddEvent(event);
  }

  // Hands the other processes' events received so far to the account.
  void AccountReceivedEvents() {
    {
      std::lock_guard lock(mailbox.mutex);
      received_events.swap(mailbox.events);
    }
    for (domain::RunEvent& event : received_events) account.AddEvent(std::move(event));
    received_events.clear();
  }

  void PublishStatus(std::uint64_t ticks_done, double rtf, bool finished) {
    msg::PlantStatus status;
    status.tick(ticks_done);
    status.stamp_ns(StampNs(static_cast<double>(ticks_done) * scenario.step_s));
    status.duration_s(scenario.duration_s);
    status.real_time_factor(rtf);
    status.deadline_misses(misses().total());
    status.finished(finished);
    edge->WriteStatus(status);
  }

  void MeasureAndPublish(std::uint64_t k, std::int64_t stamp_ns) {
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3 m = sensor->Measure(i, world->state(i));
      msg::Pose& pose = poses[i];
      pose.robot_id(static_cast<std::uint32_t>(scenario.robots[i].id));
      pose.tick(k);
      pose.stamp_ns(stamp_ns);
      pose.x_m(m[0]);
      pose.y_m(m[1]);
      pose.theta_rad(m[2]);
      pose.valid(true);
    }
  }

  void WritePoses() {
    for (const msg::Pose& pose : poses) edge->WritePose(pose);
  }

  enum class WaitResult { kDone, kStartupTimeout, kStopped };

  // Waits for the answers of the current tick (scheduler.BeginTick done, poses published),
  // re-publishing missing robots' poses (and their leaders') every retry period and every
  // robot's pose each kPoseKeepAlive. On kDone the tick is ended (misses counted) and the
  // answers are copied into the loop's buffers.
  WaitResult WaitForAnswers(const std::atomic<int>& stop_code) {
    LockstepScheduler& scheduler = mailbox.scheduler;
    std::unique_lock lock(mailbox.mutex);
    Clock::time_point keep_alive_at = Clock::now() + kPoseKeepAlive;
    while (true) {
      const LockstepScheduler::Action action = scheduler.Poll(Clock::now());
      if (action == LockstepScheduler::Action::kStep ||
          action == LockstepScheduler::Action::kDeadline) {
        break;
      }
      if (action == LockstepScheduler::Action::kStartupTimeout) {
        missing_at_startup = scheduler.Missing();
        return WaitResult::kStartupTimeout;
      }
      if (stop_code.load() >= 0) return WaitResult::kStopped;
      if (action == LockstepScheduler::Action::kRetry) {
        retry_list.clear();
        auto add = [this](std::size_t j) {
          if (j != kNoRobot &&
              std::find(retry_list.begin(), retry_list.end(), j) == retry_list.end()) {
            retry_list.push_back(j);
          }
        };
        for (std::size_t i = 0; i < n; ++i) {
          if (!scheduler.missing(i)) continue;
          add(i);
          add(mailbox.retry_leader[i]);  // the follower may have lost its leader's pose
        }
        lock.unlock();  // never hold the mutex while in DDS (intraprocess delivery calls back)
        for (std::size_t j : retry_list) edge->WritePose(poses[j]);
        lock.lock();
        continue;
      }
      if (const Clock::time_point now = Clock::now(); now >= keep_alive_at) {
        keep_alive_at = now + kPoseKeepAlive;
        lock.unlock();
        WritePoses();
        lock.lock();
        continue;
      }
      mailbox.cv.wait_until(lock, std::min(scheduler.NextWakeup(), keep_alive_at));
    }
    scheduler.EndTick();
    lockstep_misses = scheduler.misses();
    for (std::size_t i = 0; i < n; ++i) {
      answered[i] = scheduler.answered(i) ? 1 : 0;
      if (answered[i]) answers[i] = mailbox.answer[i];
      out[i] = scheduler.out(i) ? 1 : 0;
    }
    return WaitResult::kDone;
  }

  void ApplyActive() {
    for (std::size_t i = 0; i < n; ++i) {
      const bool active = out[i] == 0;
      if (world->active(i) != active) world->SetActive(i, active);
    }
  }

  // One deadline_miss event per streak of misses.
  void MissEvents(std::uint64_t k, std::int64_t stamp_ns) {
    const MissCounter& counter = misses();
    for (std::size_t i = 0; i < n; ++i) {
      if (!counter.streak_started(i)) continue;
      char detail[96];
      std::snprintf(detail, sizeof detail, "tick %llu; %llu consecutive",
                    static_cast<unsigned long long>(k),
                    static_cast<unsigned long long>(counter.consecutive_misses(i)));
      Event(stamp_ns, EventKind::kDeadlineMiss, scenario.robots[i].id, detail);
    }
  }

  // A lockstep tick (also the real-time startup tick): poses out, every answer in (or the
  // deadline), step. Returns kDone when the plant stepped.
  WaitResult LockstepTick(std::uint64_t k, double t_s, std::int64_t stamp_ns,
                          const std::atomic<int>& stop_code) {
    MeasureAndPublish(k, stamp_ns);
    {
      std::lock_guard lock(mailbox.mutex);
      mailbox.scheduler.BeginTick(k, Clock::now());
    }
    const auto poses_written = Clock::now();
    WritePoses();
    const WaitResult wait = WaitForAnswers(stop_code);
    if (k > 0 && !realtime) {
      round_trips_us.push_back(
          std::chrono::duration<double, std::micro>(Clock::now() - poses_written).count());
    }
    if (wait != WaitResult::kDone) return wait;
    ApplyActive();
    for (std::size_t i = 0; i < n; ++i) {
      if (answered[i]) {
        tau[i] = answers[i].tau_nm;
        held_tau[i] = tau[i];
        Account(i, t_s, answers[i]);
      } else {
        tau[i] = held_tau[i];  // deadline miss: hold the last torque (zero if none)
      }
      psi[i] = scenario.robots[i].disturbance.Evaluate(t_s);
    }
    world->Step(tau, psi, scenario.step_s);
    MissEvents(k, stamp_ns);
    return WaitResult::kDone;
  }

  // A real-time tick: on the wall clock, the latest torques (zero-order hold); a robot whose
  // latest answer is older than tick k - 1 (or that never answered) missed the tick.
  void RealtimeTick(std::uint64_t k, double t_s, std::int64_t stamp_ns) {
    MeasureAndPublish(k, stamp_ns);
    WritePoses();
    {
      std::lock_guard lock(mailbox.mutex);
      for (std::size_t i = 0; i < n; ++i) {
        answered[i] = mailbox.has_latest[i];
        if (answered[i]) answers[i] = mailbox.latest[i];
        out[i] = mailbox.scheduler.out(i) ? 1 : 0;
      }
    }
    ApplyActive();
    realtime_misses.BeginTick();
    for (std::size_t i = 0; i < n; ++i) {
      const bool late = !answered[i] || answers[i].tick + 1 < k;  // older than k - 1
      realtime_misses.Count(i, out[i] == 0 && late);
      tau[i] = answered[i] ? answers[i].tau_nm : Vec3::Zero();
      psi[i] = scenario.robots[i].disturbance.Evaluate(t_s);
      if (answered[i]) Account(i, t_s, answers[i]);
    }
    world->Step(tau, psi, scenario.step_s);
    MissEvents(k, stamp_ns);
  }

  // After the last tick: says "finished" (the recorder then writes its footer) until the
  // recorder's RecordSummary arrives, at most config.recorder_wait_s or until stopped.
  // Meanwhile the convoy is held, not dropped: the last tick's poses are re-sent, which the
  // agents answer from their cache, so that their pose feed does not go stale (they would brake
  // into safe stop, and say so in events, merely because the plant is winding down).
  std::optional<domain::RecordingSummary> AwaitRecording(std::uint64_t ticks_done, double rtf,
                                                         std::int64_t stamp_ns,
                                                         const std::atomic<int>& stop_code) {
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(config.recorder_wait_s));
    if (!config.quiet) {
      std::fprintf(stderr, "convoy-plant: waiting up to %s for the recorder's summary\n",
                   FormatSeconds(config.recorder_wait_s).c_str());
    }
    const std::set<int> robot_ids = RobotIds(scenario);
    msg::RecordSummary message;
    while (true) {
      PublishStatus(ticks_done, rtf, true);  // best effort: repeated until the recorder answers
      WritePoses();
      if (edge->TakeRecordSummary(message)) {
        std::string why;
        std::optional<domain::RecordingSummary> recording =
            convert::FromMsg(message, robot_ids, &why);
        if (!recording) Event(stamp_ns, EventKind::kRecordSummaryRejected, 0, why);
        return recording;
      }
      if (Clock::now() >= deadline || stop_code.load() >= 0 || mailbox.recorder_died.load()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    Event(stamp_ns, EventKind::kRecordingUnreported, 0,
          mailbox.recorder_died.load()
              ? std::string("the recorder died: summary.json has no recording section")
              : "no record summary from convoy-record within " +
                    FormatSeconds(config.recorder_wait_s) +
                    ": summary.json has no recording section");
    return std::nullopt;
  }

  // The loop's figures at the end, for the stats event and the log.
  std::string Stats(std::uint64_t ticks_done, double wall_s, double rtf,
                    Clock::time_point run_start, Clock::time_point wall_origin) {
    const MissCounter& counter = misses();
    std::ostringstream detail;
    detail << "deadline_misses " << counter.total();
    for (std::size_t i = 0; i < n; ++i) {
      if (counter.deadline_misses(i) > 0) {
        detail << "; robot " << scenario.robots[i].id << ": " << counter.deadline_misses(i);
      }
    }
    detail << "; retries " << mailbox.scheduler.retries() << "; rejected_nonfinite "
           << mailbox.rejected_samples.load() << "; unknown_robot "
           << mailbox.unknown_samples.load() << "; plant_nonfinite_inputs "
           << world->nonfinite_input_count();
    char buffer[200];
    if (realtime) {
      std::snprintf(buffer, sizeof buffer,
                    "real_time_factor %.4f; tick period p50 %.3f ms, p99 %.3f ms; ", rtf,
                    Percentile(periods_ms, 0.50), Percentile(periods_ms, 0.99));
    } else {
      std::snprintf(buffer, sizeof buffer,
                    "ticks_per_s %.1f; round_trip p50 %.1f us, p99 %.1f us; startup_s %.3f; ",
                    wall_s > 0.0 ? static_cast<double>(ticks_done) / wall_s : 0.0,
                    Percentile(round_trips_us, 0.50), Percentile(round_trips_us, 0.99),
                    std::chrono::duration<double>(wall_origin - run_start).count());
    }
    return buffer + detail.str();
  }

  const PlantAppConfig& config;
  const scenario::Scenario& scenario;
  const std::size_t n;
  const bool realtime;
  RobotIndex robots;
  Mailbox mailbox;

  // The loop's own state (no lock).
  std::unique_ptr<physics::Plant> world;
  std::optional<physics::PoseSensor> sensor;
  run::RunAccount account;
  std::unique_ptr<run::TickCsvWriter> csv;
  std::unique_ptr<run::ProgressLine> progress;
  MissCounter lockstep_misses, realtime_misses;
  std::vector<msg::Pose> poses;
  std::vector<domain::TorqueAnswer> answers;  // of the tick being stepped
  std::vector<Vec3> tau, psi, held_tau;
  std::vector<char> answered, out;
  std::vector<std::size_t> retry_list, missing_at_startup;
  std::vector<domain::RunEvent> received_events;
  std::vector<double> periods_ms;      // real time: wall time between consecutive tick starts
  std::vector<double> round_trips_us;  // lockstep: poses written -> every answer, tick 0 excluded
  std::uint64_t unknown_leader_ticks = 0;

  std::unique_ptr<PlantEdge> edge;  // last: destroyed first
};

PlantApp::PlantApp(PlantAppConfig config) : config_(std::move(config)) { config_.Validate(); }

PlantApp::~PlantApp() = default;

void PlantApp::Stop(int exit_code) noexcept {
  int expected = -1;
  stop_code_.compare_exchange_strong(expected, exit_code < 0 ? kExitInterrupted : exit_code);
}

int PlantApp::Run() {
  if (ran_) {
    error_ = "PlantApp::Run called twice";
    return kExitRunFailed;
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
    s.sensor.emplace(run::MakeSensorConfig(scenario), n, dt_s);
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
    if (!config_.out_dir.empty()) {
      std::filesystem::create_directories(config_.out_dir);
      s.csv = std::make_unique<run::TickCsvWriter>(config_.out_dir / "ticks.csv");
      s.account.AddSink(*s.csv);
    }
    if (!config_.quiet) {
      s.progress = std::make_unique<run::ProgressLine>("convoy-plant:", scenario.duration_s,
                                                       [&s] { return s.misses().total(); });
      s.account.AddSink(*s.progress);
    }
    s.edge = std::make_unique<PlantEdge>(config_, s.robots, s.mailbox);
  } catch (const std::exception& e) {
    error_ = std::string("setting up: ") + e.what();
    return kExitRunFailed;
  }
  Impl& s = *impl;

  const auto run_start = Clock::now();
  Clock::time_point first_step{};  // when tick 0 was answered (after discovery and startup)
  std::uint64_t k = 0;
  int result = kExitOk;
  auto last_status = run_start;
  const Clock::duration period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt_s));
  Clock::time_point rt_origin{}, previous_start{};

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
        result = kExitRunFailed;
        break;
      }
      if (k == 0) first_step = Clock::now();
      if (s.realtime) {
        rt_origin = Clock::now();
        previous_start = rt_origin;
      }
    } else {
      std::this_thread::sleep_until(rt_origin + static_cast<std::int64_t>(k) * period);
      const auto start = Clock::now();
      s.periods_ms.push_back(
          std::chrono::duration<double, std::milli>(start - previous_start).count());
      previous_start = start;
      s.RealtimeTick(k, t_s, stamp_ns);
    }
    s.AccountReceivedEvents();
    s.account.EndTick(t_s + dt_s);

    const auto now = Clock::now();
    const double wall_s = std::chrono::duration<double>(now - first_step).count();
    const double rtf = wall_s > 0.0 ? static_cast<double>(k) * dt_s / wall_s : 0.0;
    if (!s.realtime || now - last_status >= std::chrono::milliseconds(100) || k + 1 == ticks) {
      last_status = now;
      s.PublishStatus(k + 1, rtf, false);
    }
  }
  ticks_done_ = k;
  const auto end = Clock::now();
  const Clock::time_point wall_origin = first_step == Clock::time_point{} ? run_start : first_step;
  const double wall_s = std::chrono::duration<double>(end - wall_origin).count();
  const double rtf = wall_s > 0.0 && k > 0 ? static_cast<double>(k - 1) * dt_s / wall_s : 0.0;

  deadline_misses_ = s.misses().total();
  misses_per_robot_ = s.misses().deadline_misses();
  rejected_samples_ = s.mailbox.rejected_samples.load() + s.mailbox.unknown_samples.load();
  if (result != kExitOk) return result;  // startup failure: no summary

  const int stop_code = stop_code_.load();
  const std::int64_t end_stamp_ns = StampNs(static_cast<double>(k) * dt_s);
  if (stop_code >= 0 && k < ticks) {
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

  try {
    summary_ = s.account.Finish(static_cast<std::int64_t>(k), wall_s, std::move(recording));
    if (!config_.out_dir.empty()) {
      run::WriteSummaryJson(summary_, config_.out_dir / "summary.json");
      const std::filesystem::path txt = config_.out_dir / "summary.txt";
      std::ofstream table(txt);
      run::PrintSummaryTable(summary_, table);
      table.flush();
      if (!table) throw std::runtime_error("cannot write " + txt.string());
    }
  } catch (const std::exception& e) {
    error_ = std::string("writing the summary: ") + e.what();
    result = kExitRunFailed;
  }
  // The run is over (and the summary written): say so a few times, the status is best effort.
  for (int i = 0; i < 5; ++i) {
    s.PublishStatus(k, rtf, true);
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
  }
  if (result != kExitOk) return result;
  return stop_code >= 0 ? stop_code : kExitOk;
}

}  // namespace convoy::plant_app
