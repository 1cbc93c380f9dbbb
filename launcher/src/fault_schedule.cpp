#include "convoy/launcher/fault_schedule.hpp"

#include <algorithm>

namespace convoy::launcher {

FaultSchedule::FaultSchedule(const std::vector<scenario::Fault>& faults) {
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const scenario::Fault& fault = faults[i];
    FaultAction action;
    action.robot_id = fault.robot_id;
    action.at_s = fault.at_s;
    action.fault_at_s = fault.at_s;
    action.fault_index = i;
    switch (fault.kind) {
      case scenario::Fault::Kind::kKill:
        action.kind = FaultAction::Kind::kKill;
        break;
      case scenario::Fault::Kind::kRestart:
        action.kind = FaultAction::Kind::kRestart;
        break;
      case scenario::Fault::Kind::kStop:
        action.kind = FaultAction::Kind::kStop;
        action.duration_s = fault.duration_s;
        actions_.push_back(action);
        action.kind = FaultAction::Kind::kContinue;
        action.at_s = fault.at_s + fault.duration_s;
        break;
    }
    actions_.push_back(action);
  }
  // Stable: equal times keep the order above, which is the file's.
  std::stable_sort(actions_.begin(), actions_.end(),
                   [](const FaultAction& a, const FaultAction& b) { return a.at_s < b.at_s; });
}

std::vector<FaultAction> FaultSchedule::Due(double sim_time_s) {
  std::vector<FaultAction> due;
  while (next_ < actions_.size() && actions_[next_].at_s <= sim_time_s) {
    due.push_back(actions_[next_++]);
  }
  return due;
}

}  // namespace convoy::launcher
