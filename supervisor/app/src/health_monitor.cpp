#include "convoy/supervisor/health_monitor.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <stdexcept>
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

// Appends `from` to `into`, publishing each robot once.
void MergeInto(HealthOutcome from, HealthOutcome& into) {
  for (int id : from.publish) {
    if (std::find(into.publish.begin(), into.publish.end(), id) == into.publish.end()) {
      into.publish.push_back(id);
    }
  }
  for (SupervisorEvent& event : from.events) into.events.push_back(std::move(event));
  for (AssignmentChange& change : from.changes) into.changes.push_back(std::move(change));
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

void HealthConfig::Validate() const {
  auto check = [](const char* field, double value, bool positive) {
    if (std::isfinite(value) && (positive ? value > 0.0 : value >= 0.0)) return;
    std::ostringstream message;
    message << "health: " << field << ": expected a finite number " << (positive ? "> 0" : ">= 0")
            << ", got " << value;
    throw std::invalid_argument(message.str());
  };
  check("startup_grace_s", startup_grace_s, false);
  check("rejoin_hold_s", rejoin_hold_s, false);
  check("lease_s", lease_s, true);
  check("stall_threshold_s", stall_threshold_s, true);
  check("recovered_grace_s", recovered_grace_s, true);
}

HealthMonitor::HealthMonitor(FormationPlan plan, const HealthConfig& config, double start_s)
    : plan_(std::move(plan)), config_(config), start_s_(start_s) {
  config_.Validate();
  for (int id : plan_.robot_ids()) {
    Robot robot;
    robot.id = id;
    robots_.push_back(robot);
  }
}

HealthMonitor::HealthMonitor(FormationPlan plan, double startup_grace_s, double start_s,
                             double rejoin_hold_s)
    : HealthMonitor(
          std::move(plan),
          HealthConfig{.startup_grace_s = startup_grace_s, .rejoin_hold_s = rejoin_hold_s},
          start_s) {}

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
  std::vector<int> changed;
  for (AssignmentChange& change : changes) {
    changed.push_back(change.robot_id);
    if (change.old_role != change.new_role || change.old_leader_id != change.new_leader_id) {
      outcome.events.push_back(
          SupervisorEvent{domain::EventKind::kRechained, change.robot_id, change.Describe()});
    }
    outcome.changes.push_back(std::move(change));
  }
  // The robots behind a change get the new epoch too, unchanged: their leaders' motion is
  // about to swing, and an agent takes a new epoch as a (re)start for its divergence watchdog's
  // saturation test. Without it, a robot re-inserted metres from its slot saturated the wheels
  // of robots three to five places behind it for a whole window, and their watchdogs tripped.
  std::vector<int> behind = plan_.Behind(changed);
  changed.insert(changed.end(), behind.begin(), behind.end());
  for (int id : changed) {
    if (std::find(outcome.publish.begin(), outcome.publish.end(), id) == outcome.publish.end()) {
      outcome.publish.push_back(id);
    }
  }
  // In plan order, as the outcome promises.
  const std::vector<int>& order = plan_.robot_ids();
  std::stable_sort(outcome.publish.begin(), outcome.publish.end(), [&](int a, int b) {
    return std::find(order.begin(), order.end(), a) < std::find(order.begin(), order.end(), b);
  });
}

void HealthMonitor::Sync(const Robot& robot, HealthOutcome& outcome) {
  const bool want_present = !robot.removed && robot.health != RobotHealth::kLost;
  if (want_present == plan_.IsPresent(robot.id)) return;
  AddChanges(want_present ? plan_.MarkPresent(robot.id) : plan_.MarkLost(robot.id), outcome);
}

HealthOutcome HealthMonitor::OnAlive(int robot_id, double now_s) {
  HealthOutcome outcome;
  Robot* robot = Find(robot_id);
  if (robot == nullptr) return outcome;
  robot->suspect.reset();  // a sign of life after the stall: the loss report was stale
  if (robot->health == RobotHealth::kAlive) return outcome;
  if (robot->health == RobotHealth::kAwaited) {
    robot->await_until_s.reset();
    robot->health = RobotHealth::kAlive;
    robot->seen = true;
    Sync(*robot, outcome);
    MaybeAdmit(now_s);
    return outcome;
  }
  if (!robot->alive_since_s) robot->alive_since_s = now_s;
  const double alive_for_s = now_s - *robot->alive_since_s;
  if (alive_for_s >= config_.rejoin_hold_s) Rejoin(*robot, alive_for_s, outcome);
  return outcome;
}

void HealthMonitor::Rejoin(Robot& robot, double alive_for_s, HealthOutcome& outcome) {
  robot.health = RobotHealth::kAlive;
  robot.alive_since_s.reset();
  std::ostringstream detail;
  detail << "alive again";
  if (config_.rejoin_hold_s > 0.0) detail << " for " << alive_for_s << " s";
  if (robot.removed) detail << "; stays out: removed by an operator";
  outcome.events.push_back(
      SupervisorEvent{domain::EventKind::kRobotRejoined, robot.id, detail.str()});
  Sync(robot, outcome);
}

HealthOutcome HealthMonitor::MarkLost(Robot& robot, std::string_view why) {
  HealthOutcome outcome;
  robot.health = RobotHealth::kLost;
  robot.await_until_s.reset();
  robot.suspect.reset();
  outcome.events.push_back(
      SupervisorEvent{domain::EventKind::kRobotLost, robot.id, std::string(why)});
  Sync(robot, outcome);
  return outcome;
}

HealthOutcome HealthMonitor::OnLost(int robot_id, double /*now_s*/, std::string_view why) {
  Robot* robot = Find(robot_id);
  if (robot == nullptr || run_finished_) return {};  // the agents stop as a run ends
  if (!admitted_s_ && robot->health != RobotHealth::kLost) {
    // Startup admission: a flap, not a loss. Awaited again; the startup grace judges it.
    if (robot->health == RobotHealth::kAlive) {
      robot->health = RobotHealth::kAwaited;
      ++robot->flaps;
      ++startup_flaps_;
    }
    return {};
  }
  if (robot->health == RobotHealth::kLost) {
    robot->alive_since_s.reset();  // flapped within its rejoin hold: the hold starts over
    return {};
  }
  if (suspended_until_s_) {  // right after a stall of ours: judged once the lease is over
    if (!robot->suspect) robot->suspect = std::string(why);
    return {};
  }
  return MarkLost(*robot, why);
}

HealthOutcome HealthMonitor::OnLoopWake(double now_s) {
  HealthOutcome outcome;
  const std::optional<double> previous_s = last_wake_s_;
  last_wake_s_ = now_s;
  if (!previous_s || now_s - *previous_s <= config_.stall_threshold_s) return outcome;
  const double stall_s = now_s - *previous_s;
  suspended_until_s_ = now_s + config_.lease_s;
  std::ostringstream detail;
  detail << std::fixed << std::setprecision(3) << "loop stalled " << stall_s << " s (threshold "
         << config_.stall_threshold_s << " s): liveliness judged again " << config_.lease_s
         << " s after the resume";
  outcome.events.push_back(SupervisorEvent{domain::EventKind::kSupervisorStall, 0, detail.str()});
  return outcome;
}

void HealthMonitor::EndSuspension(double now_s, HealthOutcome& outcome) {
  if (!suspended_until_s_ || now_s < *suspended_until_s_) return;
  suspended_until_s_.reset();
  for (Robot& robot : robots_) {
    if (!robot.suspect || robot.health == RobotHealth::kLost) continue;
    const std::string why =
        *robot.suspect + " (and no sign of life within a lease after the supervisor's stall)";
    MergeInto(MarkLost(robot, why), outcome);
  }
}

void HealthMonitor::MaybeAdmit(double now_s) {
  if (admitted_s_ || (config_.admit_after_run_start && !run_started_)) return;
  for (const Robot& robot : robots_) {
    if (!robot.removed && !robot.seen) return;
  }
  admitted_s_ = now_s;
  // Every robot was matched; one in a flap now must show a sign of life within the recovered
  // grace (as after a takeover), not the rest of the startup grace.
  for (Robot& robot : robots_) {
    if (robot.health == RobotHealth::kAwaited)
      robot.await_until_s = now_s + config_.recovered_grace_s;
  }
}

HealthOutcome HealthMonitor::OnRunStarted(double now_s) {
  run_started_ = true;
  MaybeAdmit(now_s);
  return {};
}

HealthOutcome HealthMonitor::OnRunFinished(double /*now_s*/) {
  run_finished_ = true;
  return {};
}

HealthOutcome HealthMonitor::OnRunResumed(double /*now_s*/) {
  run_finished_ = false;
  return {};
}

HealthOutcome HealthMonitor::Tick(double now_s) {
  HealthOutcome outcome;
  if (run_finished_) return outcome;  // no verdict on silence after the run
  MaybeAdmit(now_s);                  // e.g. the last robot not alive was removed by an operator
  EndSuspension(now_s, outcome);
  if (suspended_until_s_) return outcome;  // no verdicts on silence during the suspension
  for (Robot& robot : robots_) {
    if (robot.health == RobotHealth::kLost && robot.alive_since_s &&
        now_s - *robot.alive_since_s >= config_.rejoin_hold_s) {
      Rejoin(robot, now_s - *robot.alive_since_s, outcome);
    }
  }
  for (Robot& robot : robots_) {  // awaited after Recover
    if (robot.health != RobotHealth::kAwaited || !robot.await_until_s ||
        now_s < *robot.await_until_s) {
      continue;
    }
    std::ostringstream why;
    if (robot.flaps > 0) {
      why << "no status within " << config_.recovered_grace_s
          << " s of the convoy's admission (status liveliness or deadline lost " << robot.flaps
          << " times before it)";
    } else {
      why << "no status within " << config_.recovered_grace_s
          << " s of taking over the formation found on the bus";
    }
    MergeInto(MarkLost(robot, why.str()), outcome);
  }
  if (grace_over_ || now_s - start_s_ < config_.startup_grace_s) return outcome;
  grace_over_ = true;
  std::ostringstream why;
  why << "no status within the startup grace of " << config_.startup_grace_s << " s";
  if (!admitted_s_) admitted_s_ = now_s;  // admitted as it is: who is not alive now is lost
  for (Robot& robot : robots_) {
    if (robot.health != RobotHealth::kAwaited) continue;
    if (!robot.seen) {
      MergeInto(MarkLost(robot, why.str()), outcome);
      continue;
    }
    std::ostringstream flapped;
    flapped << "not alive at the end of the startup grace of " << config_.startup_grace_s
            << " s (status liveliness or deadline lost " << robot.flaps
            << " times before the convoy was admitted)";
    MergeInto(MarkLost(robot, flapped.str()), outcome);
  }
  return outcome;
}

HealthOutcome HealthMonitor::Recover(const std::vector<KnownAssignment>& known, double now_s) {
  HealthOutcome outcome;
  std::uint32_t max_epoch = 0;
  for (const KnownAssignment& robot : known)
    max_epoch = std::max(max_epoch, robot.assignment.epoch);
  if (max_epoch == 0) return outcome;
  // A robot nothing was heard of while recovering (no status, no assignment) is lost: it
  // rejoins when alive, and nobody follows it meanwhile.
  std::vector<KnownAssignment> all = known;
  std::vector<int> unheard;
  for (int id : plan_.robot_ids()) {
    const bool heard = std::any_of(known.begin(), known.end(), [&](const KnownAssignment& robot) {
      return robot.robot_id == id;
    });
    if (heard) continue;
    unheard.push_back(id);
    KnownAssignment out;
    out.robot_id = id;
    all.push_back(out);  // role out, epoch 0
  }
  // Every robot at an epoch above all seen: one bump if Adopt found no difference to re-chain.
  if (plan_.Adopt(all).empty()) plan_.BumpEpoch();
  outcome.publish = plan_.robot_ids();
  grace_over_ = true;
  if (!admitted_s_) admitted_s_ = now_s;  // a recovered formation is judged at once
  for (int id : unheard) {
    outcome.events.push_back(SupervisorEvent{
        domain::EventKind::kRobotLost, id,
        "no status or assignment of it found on the bus while recovering the formation"});
  }
  for (Robot& robot : robots_) {
    if (plan_.IsPresent(robot.id)) {
      if (robot.health != RobotHealth::kAlive) {
        robot.health = RobotHealth::kAwaited;
        robot.await_until_s = now_s + config_.recovered_grace_s;
      }
    } else if (!robot.removed) {
      robot.health = RobotHealth::kLost;  // out in the recovered formation: rejoins when alive
      robot.alive_since_s.reset();
    }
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
      CommandAcceptedDetail(request_id, what, plan_.epoch(), outcome.changes.size())});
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
