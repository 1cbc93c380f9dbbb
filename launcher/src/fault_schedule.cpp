#include "convoy/launcher/fault_schedule.hpp"

#include <algorithm>

namespace convoy::launcher {
namespace {

using Kind = FaultAction::Kind;
using scenario::Fault;

}  // namespace

FaultSchedule::FaultSchedule(const std::vector<Fault>& faults) {
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const Fault& fault = faults[i];
    FaultAction action;
    action.robot_id = fault.robot_id;
    action.hosts = fault.hosts;
    action.at_s = fault.at_s;
    action.fault_at_s = fault.at_s;
    action.fault_index = i;
    action.on_wall_clock = fault.IsNetwork();
    // Pushes the start, and its end `duration_s` later (if it has one).
    auto paired = [&](Kind start, Kind end, double duration_s) {
      action.kind = start;
      action.duration_s = duration_s;
      actions_.push_back(action);
      if (duration_s > 0.0) {
        action.kind = end;
        action.at_s = fault.at_s + duration_s;
        actions_.push_back(action);
      }
    };
    switch (fault.kind) {
      case Fault::Kind::kKill:
        action.kind = Kind::kKill;
        actions_.push_back(action);
        break;
      case Fault::Kind::kRestart:
        action.kind = Kind::kRestart;
        actions_.push_back(action);
        break;
      case Fault::Kind::kStop:
        paired(Kind::kStop, Kind::kContinue, fault.duration_s);
        break;
      case Fault::Kind::kKillSupervisor:
        action.kind = Kind::kKillSupervisor;
        actions_.push_back(action);
        break;
      case Fault::Kind::kStopSupervisor:
        paired(Kind::kStopSupervisor, Kind::kContinueSupervisor, fault.duration_s);
        break;
      case Fault::Kind::kPartition:
        paired(Kind::kPartition, Kind::kHeal, fault.duration_s);
        break;
      case Fault::Kind::kPacketLoss:
        action.loss_percent = fault.loss_percent;
        paired(Kind::kLoss, Kind::kLossEnd, fault.duration_s);
        break;
      case Fault::Kind::kHostDown:
        paired(Kind::kHostDown, Kind::kHostUp,
               fault.restart_at_s ? *fault.restart_at_s - fault.at_s : 0.0);
        break;
    }
  }
  // Stable: equal times keep the order above, which is the file's.
  std::stable_sort(actions_.begin(), actions_.end(),
                   [](const FaultAction& a, const FaultAction& b) { return a.at_s < b.at_s; });
  popped_.assign(actions_.size(), false);
}

std::vector<double> FaultSchedule::SimTimes() const {
  std::vector<double> times;
  for (const FaultAction& action : actions_) {
    if (action.on_wall_clock) continue;
    if (times.empty() || times.back() != action.at_s) times.push_back(action.at_s);
  }
  return times;
}

std::vector<FaultAction> FaultSchedule::Due(double sim_time_s, double wall_s) {
  std::vector<FaultAction> due;
  for (std::size_t i = 0; i < actions_.size(); ++i) {
    if (popped_[i]) continue;
    const FaultAction& action = actions_[i];
    const bool is_due =
        action.on_wall_clock ? wall_s >= 0.0 && action.at_s <= wall_s : action.at_s <= sim_time_s;
    if (!is_due) continue;
    popped_[i] = true;
    due.push_back(action);
  }
  return due;
}

bool FaultSchedule::done() const {
  return std::all_of(popped_.begin(), popped_.end(), [](bool popped) { return popped; });
}

}  // namespace convoy::launcher
