#pragma once
// The scenario's scripted faults as a time-ordered list of actions. Pure: no process, no
// network, no clock. Used by `convoy launch` (which signals processes and sets network rules)
// and `convoy sim` (which marks robots lost and present in its formation plan).
//
// Two clocks: process faults (agents, the supervisor) are due at sim times; network faults
// (partition, packet_loss, host_down) at the launcher's wall clock since tick 0, because a
// partitioned plant may not be able to tell the launcher its sim time (scenario.proto, Fault).
#include <cstddef>
#include <string>
#include <vector>

#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {

struct FaultAction {
  // Paired kinds: a fault with a duration is its start at at_s and its end at at_s + duration_s
  // (kStop/kContinue, kStopSupervisor/kContinueSupervisor, kPartition/kHeal, kLoss/kLossEnd,
  // kHostDown/kHostUp when it restarts).
  enum class Kind {
    kKill,
    kStop,
    kContinue,
    kRestart,  // an agent
    kKillSupervisor,
    kStopSupervisor,
    kContinueSupervisor,  // the primary supervisor
    kPartition,
    kHeal,
    kLoss,
    kLossEnd,
    kHostDown,
    kHostUp,  // hosts
  };
  Kind kind = Kind::kKill;
  int robot_id = 0;                // agent kinds
  std::vector<std::string> hosts;  // host kinds (kLoss, kLossEnd: empty = every host)
  double loss_percent = 0.0;       // kLoss
  double at_s = 0.0;               // due at: sim time, or wall time since tick 0 (on_wall_clock)
  bool on_wall_clock = false;      // a network fault's action
  double fault_at_s = 0.0;         // the scripted fault's at_s (for an end: its start's)
  double duration_s = 0.0;         // paired kinds: how long the fault lasts; 0 otherwise
  std::size_t fault_index = 0;     // the fault's position in the scenario

  // A kill or a stop takes the robot out of the convoy; a restart or a continue brings it back.
  bool TakesRobotOut() const { return kind == Kind::kKill || kind == Kind::kStop; }
  bool IsAgentAction() const { return kind <= Kind::kRestart; }
};

class FaultSchedule {
 public:
  explicit FaultSchedule(const std::vector<scenario::Fault>& faults);

  // Pops every action due (at_s <= the time of its clock) in schedule order: by time, ties in
  // file order (a fault's end counts as written right after its start). wall_s < 0: the wall
  // clock has not started (no tick 0 yet), so no network action is due.
  std::vector<FaultAction> Due(double sim_time_s, double wall_s = -1.0);

  const std::vector<FaultAction>& actions() const { return actions_; }  // the whole schedule
  // The due times of the sim-time actions, in order, repeats removed: a lockstep plant holds
  // at each until the launcher has applied what is due (convoy-plant --hold-at-s).
  std::vector<double> SimTimes() const;
  bool done() const;

 private:
  std::vector<FaultAction> actions_;
  std::vector<bool> popped_;
};

}  // namespace convoy::launcher
