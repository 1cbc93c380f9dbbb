#pragma once
// The scenario's scripted faults (kill_agent, stop_agent for a duration, restart_agent) as a
// time-ordered list of actions on agents, due at sim times. Pure: no process, no clock. Used by
// `convoy launch` (which signals the agent processes) and `convoy sim` (which marks the robots
// lost and present in its formation plan).
#include <cstddef>
#include <vector>

#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {

struct FaultAction {
  // kStop and kContinue come in pairs: a stop_agent of duration D is a kStop at at_s and a
  // kContinue at at_s + D.
  enum class Kind { kKill, kStop, kContinue, kRestart };
  Kind kind = Kind::kKill;
  int robot_id = 0;
  double at_s = 0.0;            // sim time it is due at
  double fault_at_s = 0.0;      // the scripted fault's at_s (for a kContinue: its stop's)
  double duration_s = 0.0;      // kStop, kContinue: how long the stop lasts; 0 otherwise
  std::size_t fault_index = 0;  // the fault's position in the scenario (a kContinue: its stop's)

  // A kill or a stop takes the robot out of the convoy; a restart or a continue brings it back.
  bool TakesRobotOut() const { return kind == Kind::kKill || kind == Kind::kStop; }
};

class FaultSchedule {
 public:
  explicit FaultSchedule(const std::vector<scenario::Fault>& faults);

  // Pops every action due by `sim_time_s` (at_s <= sim_time_s), in schedule order: by time,
  // ties in file order (a stop's continue counts as written right after its stop).
  std::vector<FaultAction> Due(double sim_time_s);

  const std::vector<FaultAction>& actions() const { return actions_; }  // the whole schedule
  bool done() const { return next_ == actions_.size(); }

 private:
  std::vector<FaultAction> actions_;
  std::size_t next_ = 0;
};

}  // namespace convoy::launcher
