#include "plant_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>
#include <thread>
#include <utility>

#include "convoy/control/formation.hpp"
#include "convoy/convert/wire.hpp"

namespace convoy::plant_app {

namespace {

using control::Vec3;
using domain::EventKind;
// Lockstep: while a tick is outstanding, every robot's pose of it is re-sent this often (the
// agents that answered already answer again from their cache). Otherwise an agent that answered
// sees its pose feed go stale (convoy-agent --stale-ms, 500 ms by default) and brakes into safe
// stop merely because the plant waits for a slow robot: lockstep_deadline_ms may be longer than
// that, and a single slow agent then put the whole convoy into safe stop.
constexpr auto kPoseKeepAlive = std::chrono::milliseconds(100);
// Lockstep's warm-up after tick 0 (LockstepScheduler::Config): the first ticks wait up to 2 s
// for a robot; a dead one is declared out by the supervisor within about a second.
constexpr std::uint64_t kLockstepWarmupTicks = 10;
constexpr int kLockstepWarmupDeadlineS = 2;
// A hold at a scripted fault's tick (AwaitFaultsApplied): the launcher polls every 20 ms, so
// it answers within tens of ms; a launcher that does not answer costs this much, once per fault.
constexpr auto kFaultHoldTimeout = std::chrono::seconds(10);
constexpr auto kFaultHoldPoll = std::chrono::milliseconds(2);
constexpr auto kFaultHoldRefresh = kPoseKeepAlive;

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

}  // namespace

std::int64_t StampNs(double t_s) { return std::llround(t_s * 1e9); }

std::string FormatSeconds(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g s", s);
  return buffer;
}

LockstepScheduler::Config SchedulerConfig(const PlantAppConfig& config) {
  auto duration = [](double ms) {
    return std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double, std::milli>(ms));
  };
  LockstepScheduler::Config scheduler{
      config.scenario.robots.size(), duration(config.scenario.plant.lockstep_deadline_ms),
      duration(config.retry_ms), duration(1e3 * config.startup_timeout_s)};
  scheduler.warmup_ticks = kLockstepWarmupTicks;
  scheduler.warmup_deadline = std::chrono::seconds(kLockstepWarmupDeadlineS);
  return scheduler;
}

void PlantApp::Impl::Account(std::size_t i, double t_s, const domain::TorqueAnswer& answer) {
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

void PlantApp::Impl::Event(std::int64_t stamp_ns, EventKind kind, int robot_id,
                           const std::string& detail) {
  const domain::RunEvent event{static_cast<double>(stamp_ns) / 1e9, kind, robot_id, detail};
  edge->WriteEvent(event);
  account.AddEvent(event);
}

void PlantApp::Impl::IoError(std::int64_t stamp_ns, const std::string& cause) {
  if (std::find(io_errors.begin(), io_errors.end(), cause) != io_errors.end()) return;  // again
  io_errors.push_back(cause);
  if (io_error.empty()) io_error = cause;
  if (edge) Event(stamp_ns, EventKind::kIoError, 0, cause);
}

void PlantApp::Impl::AccountReceivedEvents() {
  {
    std::lock_guard lock(mailbox.mutex);
    received_events.swap(mailbox.events);
  }
  for (domain::RunEvent& event : received_events) account.AddEvent(std::move(event));
  received_events.clear();
}

void PlantApp::Impl::PublishStatus(std::uint64_t ticks_done, double rtf, bool finished) {
  msg::PlantStatus status;
  status.tick(ticks_done);
  status.stamp_ns(StampNs(static_cast<double>(ticks_done) * scenario.step_s));
  status.duration_s(scenario.duration_s);
  status.real_time_factor(rtf);
  status.deadline_misses(misses().total());
  status.finished(finished);
  edge->WriteStatus(status);
}

void PlantApp::Impl::MeasureAndPublish(std::uint64_t k, std::int64_t stamp_ns) {
  mailbox.published_tick.store(k, std::memory_order_release);  // before any pose k goes out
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
    // tau holds what the last step applied (nothing before tick 0's step).
    pose.applied_tau_known(k > 0);
    pose.applied_tau_nm({tau[i][0], tau[i][1], tau[i][2]});
  }
}

control::Vec3 PlantApp::Impl::WithinTorqueLimit(std::size_t i, control::Vec3 tau_nm) {
  if (control::SaturateTorques(tau_nm, scenario.robots[i].model.torque_limit_nm)) {
    ++torque_clamped[i];
  }
  return tau_nm;
}

void PlantApp::Impl::AddRetry(std::size_t i) {
  const auto add = [this](std::size_t j) {
    if (j != kNoRobot && std::find(retry_list.begin(), retry_list.end(), j) == retry_list.end()) {
      retry_list.push_back(j);
    }
  };
  add(i);
  add(mailbox.retry_leader[i]);  // the follower may have lost its leader's pose
}

void PlantApp::Impl::WritePoses() { edge->WritePoses(poses); }

PlantApp::Impl::WaitResult PlantApp::Impl::WaitForAnswers(const std::atomic<int>& stop_code) {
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
      for (std::size_t i = 0; i < n; ++i) {
        if (scheduler.missing(i)) AddRetry(i);
      }
      lock.unlock();  // never hold the mutex while in DDS (intraprocess delivery calls back)
      edge->WritePoses(poses, retry_list);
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

void PlantApp::Impl::ApplyActive() {
  for (std::size_t i = 0; i < n; ++i) {
    const bool active = out[i] == 0;
    if (world->active(i) != active) world->SetActive(i, active);
  }
}

void PlantApp::Impl::MissEvents(std::uint64_t k, std::int64_t stamp_ns) {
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

PlantApp::Impl::WaitResult PlantApp::Impl::LockstepTick(std::uint64_t k, double t_s,
                                                        std::int64_t stamp_ns,
                                                        const std::atomic<int>& stop_code) {
  MeasureAndPublish(k, stamp_ns);
  {
    std::lock_guard lock(mailbox.mutex);
    mailbox.scheduler.BeginTick(k, Clock::now());
  }
  const auto poses_written = Clock::now();
  WritePoses();
  edge->ForwardAnswers(Clock::now(), false);  // while the agents compute
  const WaitResult wait = WaitForAnswers(stop_code);
  if (k > 0 && !realtime) {
    round_trips_us.push_back(
        std::chrono::duration<double, std::micro>(Clock::now() - poses_written).count());
  }
  if (wait != WaitResult::kDone) return wait;
  ApplyActive();
  const double torque_timeout_s = scenario.plant.torque_timeout_ms * 1e-3;
  for (std::size_t i = 0; i < n; ++i) {
    if (answered[i]) answered_at_s[i] = t_s;
    // A robot silent for plant.torque_timeout_ms of sim time (deadline misses in a row, or out
    // of the convoy and cut off) has its wheels braked as in real time, not driven on.
    if (TorqueTimedOut(i, !answered[i] && t_s - answered_at_s[i] > torque_timeout_s, t_s,
                       stamp_ns)) {
      tau[i] = StoppingTorque(i);
    } else if (answered[i]) {
      tau[i] = WithinTorqueLimit(i, answers[i].tau_nm);
      held_tau[i] = tau[i];
      Account(i, t_s, answers[i]);
    } else {
      tau[i] = held_tau[i];  // deadline miss: hold the last torque (zero if none)
    }
    psi[i] = scenario.robots[i].disturbance.Evaluate(t_s);
  }
  MirrorRos2(k, stamp_ns);
  ApplyBoardTorques(Clock::now());
  world->Step(tau, psi, scenario.step_s);
  SendBoardFeedback(Clock::now());
  MissEvents(k, stamp_ns);
  return WaitResult::kDone;
}

void PlantApp::Impl::MirrorRos2(std::uint64_t k, std::int64_t stamp_ns) {
  Ros2Mirror* mirror = edge->ros2_mirror();
  if (mirror == nullptr) return;
  const auto every = static_cast<std::uint64_t>(
      std::max(1.0, std::ceil(1.0 / (kRos2MirrorRateHz * scenario.step_s) - 1e-9)));
  if (k % every != 0) return;
  for (std::size_t i = 0; i < n; ++i) {
    mirror->PublishPose(i, stamp_ns, world->state(i).q);
    if (!answered[i]) continue;
    const domain::TorqueAnswer& answer = answers[i];
    if (answer.role == domain::Role::kLeader) {
      mirror->PublishReference(i, stamp_ns, answer.reference);
    } else if (answer.role == domain::Role::kFollower) {
      const std::size_t leader = robots.Of(answer.leader_id);
      if (leader == kNoRobot) continue;
      mirror->PublishReference(i, stamp_ns,
                               control::FollowerPoseAt(world->state(leader).q, answer.reference));
    }
  }
}

void PlantApp::Impl::ApplyBoardTorques(Clock::time_point now) {
  if (!boards) return;
  const double now_ms = BoardsNowMs(now);
  boards->Poll(now_ms);
  for (std::size_t i = 0; i < n; ++i) {
    if (!boards->Drives(i)) continue;
    // The motors' limit, not counted in torque_clamped: a board's PWM quantisation can round a
    // torque at the limit a fraction of a step past it (1.4 N m -> PWM 113 -> 1.4026 N m).
    tau[i] = boards->DeliveredTorquesNm(i, now_ms);
    control::SaturateTorques(tau[i], scenario.robots[i].model.torque_limit_nm);
  }
}

void PlantApp::Impl::SendBoardFeedback(Clock::time_point now) {
  if (!boards) return;
  const double now_ms = BoardsNowMs(now);
  for (std::size_t i = 0; i < n; ++i) {
    if (!boards->Drives(i)) continue;
    const physics::RobotState& state = world->state(i);
    boards->SendFeedback(
        i, control::WheelJacobian(scenario.robots[i].model, state.q[2]) * state.q_dot, now_ms);
  }
}

void PlantApp::Impl::HoldBoards() {
  // The boards stay on the line, answering within a tick as during the run: their drivers
  // would report them gone, and their agents brake, merely because the plant waits.
  for (int slice = 0; slice < (boards ? 5 : 1); ++slice) {
    std::this_thread::sleep_for(std::chrono::milliseconds(boards ? 10 : 50));
    if (boards) {
      boards->Poll(BoardsNowMs(Clock::now()));
      SendBoardFeedback(Clock::now());
    }
  }
}

void PlantApp::Impl::AwaitAdmission(const std::atomic<int>& stop_code) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(config.admission_wait_s));
  const auto started = Clock::now();
  while (!mailbox.convoy_admitted.load()) {
    if (stop_code.load() >= 0) return;
    if (Clock::now() >= deadline) {
      const std::string why = "the supervisor did not admit the convoy within " +
                              FormatSeconds(config.admission_wait_s) +
                              " of tick 0 (no convoy_admitted event reached the plant): running "
                              "on unsupervised";
      std::fprintf(stderr, "convoy-plant: %s\n", why.c_str());
      Event(StampNs(scenario.step_s), EventKind::kAdmissionTimeout, 0, why);
      return;
    }
    PublishStatus(1, 0.0, false);  // tick 0 stepped: the supervisor's cue to admit
    WritePoses();                  // tick 0's poses again: the agents answer from their cache
    HoldBoards();
  }
  if (!config.quiet) {
    std::fprintf(stderr, "convoy-plant: the supervisor admitted the convoy %.2f s after tick 0\n",
                 std::chrono::duration<double>(Clock::now() - started).count());
  }
}

void PlantApp::Impl::AwaitFaultsApplied(std::uint64_t ticks_done, std::int64_t reached_ns,
                                        const std::atomic<int>& stop_code) {
  const auto started = Clock::now();
  auto refreshed = started;
  PublishStatus(ticks_done, 0.0, false);  // the launcher's cue: sim time has reached the fault
  while (mailbox.faults_applied_ns.load() < reached_ns) {
    if (stop_code.load() >= 0) return;
    const auto now = Clock::now();
    if (now - started >= kFaultHoldTimeout) {
      std::fprintf(stderr,
                   "convoy-plant: no faults_applied event for t = %.3f s within %s of wall time: "
                   "stepping on (the scripted fault lands late, if at all)\n",
                   static_cast<double>(reached_ns) * 1e-9,
                   FormatSeconds(std::chrono::duration<double>(kFaultHoldTimeout).count()).c_str());
      return;
    }
    if (now - refreshed >= kFaultHoldRefresh) {
      refreshed = now;
      PublishStatus(ticks_done, 0.0, false);  // again, in case the first one was lost
      WritePoses();  // tick k's poses again: the agents answer from their cache, not stale
    }
    if (boards) {
      HoldBoards();
    } else {
      std::this_thread::sleep_for(kFaultHoldPoll);
    }
  }
}

std::optional<domain::RecordingSummary> PlantApp::Impl::AwaitRecording(
    std::uint64_t ticks_done, double rtf, std::int64_t stamp_ns,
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
    HoldBoards();
  }
  Event(stamp_ns, EventKind::kRecordingUnreported, 0,
        mailbox.recorder_died.load()
            ? std::string("the recorder died: summary.json has no recording section")
            : "no record summary from convoy-record within " +
                  FormatSeconds(config.recorder_wait_s) +
                  ": summary.json has no recording section");
  return std::nullopt;
}

std::string PlantApp::Impl::Stats(std::uint64_t ticks_done, double wall_s, double rtf,
                                  Clock::time_point run_start, Clock::time_point wall_origin) {
  const MissCounter& counter = misses();
  std::ostringstream detail;
  detail << "deadline_misses " << counter.total();
  for (std::size_t i = 0; i < n; ++i) {
    if (counter.deadline_misses(i) > 0) {
      detail << "; robot " << scenario.robots[i].id << ": " << counter.deadline_misses(i);
    }
  }
  std::uint64_t clamped = 0;
  for (std::uint64_t c : torque_clamped) clamped += c;
  detail << "; torque_clamped " << clamped;
  for (std::size_t i = 0; i < n; ++i) {
    if (torque_clamped[i] > 0) {
      detail << "; robot " << scenario.robots[i].id << ": " << torque_clamped[i];
    }
  }
  if (edge && edge->forwards_answers()) {
    detail << "; answer_batches " << edge->answer_batches() << "; answers_not_forwarded "
           << mailbox.forward_dropped + edge->answer_write_failures();
  }
  detail << "; retries " << mailbox.scheduler.retries() << "; rejected_nonfinite "
         << mailbox.rejected_samples.load() << "; unknown_robot " << mailbox.unknown_samples.load()
         << "; future_answers " << mailbox.future_answers.load() << "; foreign_robot "
         << (edge ? edge->RefusedForeignTorques() : 0) << "; plant_nonfinite_inputs "
         << world->nonfinite_input_count() << "; events_refused "
         << mailbox.rejected_events.load() + mailbox.events_over_limit.load();
  if (boards) detail << "; boards: " << boards->Describe(scenario);
  char buffer[320];
  if (realtime) {
    // The stalls are counted apart: the period of a stalled tick is not in the percentiles.
    std::snprintf(buffer, sizeof buffer,
                  "real_time_factor %.4f; tick period p50 %.3f ms, p99 %.3f ms; stalls %llu "
                  "(%.3f s of wall time lost); torque_timeouts %llu; pose_resends %llu; ",
                  rtf, Percentile(periods_ms, 0.50), Percentile(periods_ms, 0.99),
                  static_cast<unsigned long long>(pacer ? pacer->stalls() : 0),
                  pacer ? std::chrono::duration<double>(pacer->stalled()).count() : 0.0,
                  static_cast<unsigned long long>(torque_timeouts),
                  static_cast<unsigned long long>(pose_resends));
  } else {
    std::snprintf(buffer, sizeof buffer,
                  "ticks_per_s %.1f; round_trip p50 %.1f us, p99 %.1f us; startup_s %.3f; "
                  "torque_timeouts %llu; ",
                  wall_s > 0.0 ? static_cast<double>(ticks_done) / wall_s : 0.0,
                  Percentile(round_trips_us, 0.50), Percentile(round_trips_us, 0.99),
                  std::chrono::duration<double>(wall_origin - run_start).count(),
                  static_cast<unsigned long long>(torque_timeouts));
  }
  return buffer + detail.str();
}

}  // namespace convoy::plant_app
