#include "convoy/run/run_account.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <utility>

namespace convoy::run {
namespace {

std::int64_t MonotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace

domain::RobotTick RobotTickOf(double t_s, const domain::TorqueAnswer& answer,
                              const control::Vec3& q, const control::Vec3& q_leader) {
  domain::RobotTick tick;
  tick.t_s = t_s;
  tick.robot_id = answer.robot_id;
  tick.role = answer.role;
  tick.leader_id = answer.role == domain::Role::kFollower ? answer.leader_id : 0;
  tick.q = q;
  tick.reference = answer.reference;
  tick.error = answer.role == domain::Role::kFollower ? FollowerError(q_leader, q, answer.reference)
                                                      : LeaderError(q, answer.reference);
  tick.tau_nm = answer.tau_nm;
  tick.z_hat = answer.z_hat;
  tick.e_hat2 = answer.e_hat2;
  tick.saturated = answer.saturated;
  tick.status = answer.step_status;
  return tick;
}

RunAccount::RunAccount(const scenario::Scenario& scenario, std::string mode, std::string plant)
    : scenario_(scenario), mode_(std::move(mode)), plant_(std::move(plant)) {
  const double window_start_s = std::max(0.0, scenario.duration_s - 10.0);
  metrics_.reserve(scenario.robots.size());
  for (const scenario::RobotConfig& robot : scenario.robots) {
    metrics_.emplace_back(robot.id, window_start_s);
  }
}

void RunAccount::AddStep(double t_s, double dt_s, std::size_t index,
                         const domain::TorqueAnswer& answer, const control::Vec3& q,
                         const control::Vec3& q_leader) {
  const domain::RobotTick tick = RobotTickOf(t_s, answer, q, q_leader);
  if (tick.role != domain::Role::kOut) {
    const std::optional<int> leader =
        tick.role == domain::Role::kFollower ? std::optional<int>(tick.leader_id) : std::nullopt;
    metrics_.at(index).Add(t_s, dt_s, tick.role, leader, tick.error, tick.tau_nm, tick.z_hat,
                           tick.saturated);
  }
  for (RunSink* sink : sinks_) sink->OnRobotTick(tick);
}

void RunAccount::AddEvent(domain::RunEvent event) {
  for (RunSink* sink : sinks_) sink->OnEvent(event);
  events_.push_back(std::move(event));
}

void RunAccount::EndTick(double t_end_s) {
  for (RunSink* sink : sinks_) sink->OnTickEnd(t_end_s);
}

RunSummary RunAccount::Finish(std::int64_t ticks, double wall_s,
                              std::optional<domain::RecordingSummary> recording,
                              std::vector<std::string>* sink_errors) {
  RunSummary summary;
  summary.scenario = scenario_.name;
  summary.mode = mode_;
  summary.plant = plant_;
  summary.controller = control::ToString(scenario_.controller.kind);
  summary.robots = static_cast<int>(scenario_.robots.size());
  summary.duration_s = scenario_.duration_s;
  summary.ticks = ticks;
  summary.wall_s = wall_s;
  for (const RobotMetrics& m : metrics_) summary.per_robot.push_back(m.Summary());
  summary.events = events_;
  for (RunSink* sink : sinks_) {
    if (sink_errors == nullptr) {
      sink->OnFinish(summary);
      continue;
    }
    try {
      sink->OnFinish(summary);
    } catch (const std::exception& e) {
      sink_errors->push_back(e.what());
    }
  }
  summary.recording = std::move(recording);
  return summary;
}

ProgressLine::ProgressLine(std::string prefix, double duration_s,
                           std::function<std::uint64_t()> misses)
    : prefix_(std::move(prefix)),
      duration_s_(duration_s),
      misses_(std::move(misses)),
      tty_(isatty(STDERR_FILENO) != 0),
      start_ns_(MonotonicNs()),
      last_ns_(start_ns_) {}

void ProgressLine::OnTickEnd(double t_end_s) {
  const std::int64_t now_ns = MonotonicNs();
  if (now_ns - last_ns_ < 1'000'000'000) return;
  last_ns_ = now_ns;
  const double wall_s = static_cast<double>(now_ns - start_ns_) * 1e-9;
  char misses[40] = "";
  if (misses_) {
    std::snprintf(misses, sizeof misses, ", %llu misses",
                  static_cast<unsigned long long>(misses_()));
  }
  std::fprintf(stderr, "%s%s t = %6.1f / %.1f s  (%.2fx real time%s)%s", tty_ ? "\r" : "",
               prefix_.c_str(), t_end_s, duration_s_, t_end_s / wall_s, misses, tty_ ? "" : "\n");
}

void ProgressLine::OnFinish(const RunSummary&) {
  if (tty_) std::fprintf(stderr, "\r%60s\r", "");
}

}  // namespace convoy::run
