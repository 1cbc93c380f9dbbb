#include "convoy/supervisor/health_monitor.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>
#include <utility>

namespace convoy::supervisor {
namespace {

std::string RobotWhat(std::string_view verb, int robot_id) {
  std::string what(verb);
  return what.append(" robot ").append(std::to_string(robot_id));
}

std::string UnknownRobot(const FormationPlan& plan) {
  std::string reason = "unknown robot (the scenario has robots";
  for (int id : plan.robot_ids()) reason.append(" ").append(std::to_string(id));
  return reason.append(")");
}

}  // namespace

const char* ToString(RobotHealth health) {
  switch (health) {
    case RobotHealth::kAwaited:
      return "awaited";
    case RobotHealth::kAlive:
      return "alive";
    case RobotHealth::kLost:
      return "lost";
  }
  return "?";
}

std::string CommandAcceptedDetail(std::uint64_t request_id, std::string_view what,
                                  std::uint32_t epoch, std::size_t changed) {
  std::ostringstream detail;
  detail << "request=" << request_id << " " << what << ": epoch=" << epoch
         << " changed=" << changed;
  return detail.str();
}

std::string CommandRejectedDetail(std::uint64_t request_id, std::string_view what,
                                  std::string_view reason) {
  std::ostringstream detail;
  detail << "request=" << request_id << " " << what << " rejected: " << reason;
  return detail.str();
}

std::optional<std::uint64_t> DetailValue(std::string_view detail, std::string_view key) {
  for (std::size_t pos = detail.find(key); pos != std::string_view::npos;
       pos = detail.find(key, pos + 1)) {
    const bool word_start = pos == 0 || detail[pos - 1] == ' ';
    const std::size_t eq = pos + key.size();
    if (!word_start || eq >= detail.size() || detail[eq] != '=') continue;
    std::uint64_t value = 0;
    const char* first = detail.data() + eq + 1;
    const char* last = detail.data() + detail.size();
    const auto [end, error] = std::from_chars(first, last, value);
    if (error == std::errc() && end != first) return value;
  }
  return std::nullopt;
}

std::optional<std::string> FormationProblem(const control::FormationReference& reference) {
  if (!reference.offset.allFinite() || !reference.amplitude.allFinite() ||
      !reference.omega_rad_s.allFinite() || !reference.phase_rad.allFinite()) {
    return std::string("formation: expected finite values");
  }
  // d*(t) must stay strictly positive: A_F is singular at d = 0 (Eq. 7).
  if (!(reference.offset[0] > std::abs(reference.amplitude[0]))) {
    std::ostringstream reason;
    reason << "formation d_m: expected d_m > |amplitude_d_m|, got d_m = " << reference.offset[0]
           << ", amplitude_d_m = " << reference.amplitude[0];
    return reason.str();
  }
  return std::nullopt;
}

HealthMonitor::HealthMonitor(FormationPlan plan, double startup_grace_s, double start_s,
                             double rejoin_hold_s)
    : plan_(std::move(plan)),
      startup_grace_s_(startup_grace_s),
      start_s_(start_s),
      rejoin_hold_s_(rejoin_hold_s) {
  for (int id : plan_.robot_ids()) {
    Robot robot;
    robot.id = id;
    robots_.push_back(robot);
  }
}

HealthMonitor::Robot* HealthMonitor::Find(int robot_id) {
  for (Robot& robot : robots_) {
    if (robot.id == robot_id) return &robot;
  }
  return nullptr;
}

const HealthMonitor::Robot* HealthMonitor::Find(int robot_id) const {
  return const_cast<HealthMonitor*>(this)->Find(robot_id);
}

RobotHealth HealthMonitor::health(int robot_id) const {
  const Robot* robot = Find(robot_id);
  return robot != nullptr ? robot->health : RobotHealth::kLost;
}

bool HealthMonitor::removed(int robot_id) const {
  const Robot* robot = Find(robot_id);
  return robot != nullptr && robot->removed;
}

void HealthMonitor::AddChanges(std::vector<AssignmentChange> changes, HealthOutcome& outcome) {
  for (AssignmentChange& change : changes) {
    if (std::find(outcome.publish.begin(), outcome.publish.end(), change.robot_id) ==
        outcome.publish.end()) {
      outcome.publish.push_back(change.robot_id);
    }
    if (change.old_role != change.new_role || change.old_leader_id != change.new_leader_id) {
      outcome.events.push_back(
          SupervisorEvent{domain::EventKind::kRechained, change.robot_id, change.Describe()});
    }
    outcome.changes.push_back(std::move(change));
  }
}

void HealthMonitor::Sync(const Robot& robot, HealthOutcome& outcome) {
  const bool want_present = !robot.removed && robot.health != RobotHealth::kLost;
  if (want_present == plan_.IsPresent(robot.id)) return;
  AddChanges(want_present ? plan_.MarkPresent(robot.id) : plan_.MarkLost(robot.id), outcome);
}

HealthOutcome HealthMonitor::OnAlive(int robot_id, double now_s) {
  HealthOutcome outcome;
  Robot* robot = Find(robot_id);
  if (robot == nullptr || robot->health == RobotHealth::kAlive) return outcome;
  if (robot->health == RobotHealth::kAwaited) {
    robot->health = RobotHealth::kAlive;
    Sync(*robot, outcome);
    return outcome;
  }
  if (!robot->alive_since_s) robot->alive_since_s = now_s;
  const double alive_for_s = now_s - *robot->alive_since_s;
  if (alive_for_s >= rejoin_hold_s_) Rejoin(*robot, alive_for_s, outcome);
  return outcome;
}

void HealthMonitor::Rejoin(Robot& robot, double alive_for_s, HealthOutcome& outcome) {
  robot.health = RobotHealth::kAlive;
  robot.alive_since_s.reset();
  std::ostringstream detail;
  detail << "alive again";
  if (rejoin_hold_s_ > 0.0) detail << " for " << alive_for_s << " s";
  if (robot.removed) detail << "; stays out: removed by an operator";
  outcome.events.push_back(SupervisorEvent{domain::EventKind::kRobotRejoined, robot.id, detail.str()});
  Sync(robot, outcome);
}

HealthOutcome HealthMonitor::OnLost(int robot_id, double /*now_s*/, std::string_view why) {
  HealthOutcome outcome;
  Robot* robot = Find(robot_id);
  if (robot == nullptr) return outcome;
  if (robot->health == RobotHealth::kLost) {
    robot->alive_since_s.reset();  // flapped within its rejoin hold: the hold starts over
    return outcome;
  }
  robot->health = RobotHealth::kLost;
  outcome.events.push_back(SupervisorEvent{domain::EventKind::kRobotLost, robot_id, std::string(why)});
  Sync(*robot, outcome);
  return outcome;
}

HealthOutcome HealthMonitor::Tick(double now_s) {
  HealthOutcome outcome;
  for (Robot& robot : robots_) {
    if (robot.health == RobotHealth::kLost && robot.alive_since_s &&
        now_s - *robot.alive_since_s >= rejoin_hold_s_) {
      Rejoin(robot, now_s - *robot.alive_since_s, outcome);
    }
  }
  if (grace_over_ || now_s - start_s_ < startup_grace_s_) return outcome;
  grace_over_ = true;
  std::ostringstream why;
  why << "no status within the startup grace of " << startup_grace_s_ << " s";
  for (Robot& robot : robots_) {
    if (robot.health != RobotHealth::kAwaited) continue;
    robot.health = RobotHealth::kLost;
    outcome.events.push_back(SupervisorEvent{domain::EventKind::kRobotLost, robot.id, why.str()});
    Sync(robot, outcome);
  }
  return outcome;
}

HealthOutcome HealthMonitor::Rejected(int robot_id, std::uint64_t request_id, std::string_view what,
                                      std::string_view reason) const {
  HealthOutcome outcome;
  outcome.events.push_back(SupervisorEvent{domain::EventKind::kCommandRejected, robot_id,
                                           CommandRejectedDetail(request_id, what, reason)});
  return outcome;
}

void HealthMonitor::Accepted(int robot_id, std::uint64_t request_id, std::string_view what,
                             HealthOutcome& outcome) const {
  outcome.events.push_back(SupervisorEvent{
      domain::EventKind::kCommand, robot_id,
      CommandAcceptedDetail(request_id, what, plan_.epoch(), outcome.publish.size())});
}

HealthOutcome HealthMonitor::Remove(int robot_id, std::uint64_t request_id) {
  const std::string what = RobotWhat("remove", robot_id);
  Robot* robot = Find(robot_id);
  if (robot == nullptr) return Rejected(robot_id, request_id, what, UnknownRobot(plan_));
  HealthOutcome outcome;
  robot->removed = true;
  Sync(*robot, outcome);
  Accepted(robot_id, request_id, what, outcome);
  return outcome;
}

HealthOutcome HealthMonitor::Reinsert(int robot_id, std::uint64_t request_id) {
  std::string what = RobotWhat("reinsert", robot_id);
  Robot* robot = Find(robot_id);
  if (robot == nullptr) return Rejected(robot_id, request_id, what, UnknownRobot(plan_));
  HealthOutcome outcome;
  if (!robot->removed) {
    what += " (was not removed)";
  } else if (robot->health == RobotHealth::kLost) {
    what += " (lost: rejoins when alive)";
  }
  robot->removed = false;
  Sync(*robot, outcome);
  Accepted(robot_id, request_id, what, outcome);
  return outcome;
}

HealthOutcome HealthMonitor::SetFormation(int robot_id,
                                          const control::FormationReference& reference,
                                          std::uint64_t request_id) {
  const std::string what = RobotWhat("set-formation", robot_id);
  if (Find(robot_id) == nullptr) return Rejected(robot_id, request_id, what, UnknownRobot(plan_));
  if (std::optional<std::string> problem = FormationProblem(reference)) {
    return Rejected(robot_id, request_id, what, *problem);
  }
  HealthOutcome outcome;
  AddChanges(plan_.SetFormation(robot_id, reference), outcome);
  Accepted(robot_id, request_id, what, outcome);
  return outcome;
}

}  // namespace convoy::supervisor
