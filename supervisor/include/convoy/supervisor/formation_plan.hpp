#pragma once
// Who leads whom, as robots come and go. The scenario configures a tree (normally a chain:
// robot k+1 follows robot k, Remark 1 of the paper); robots can be lost (process died,
// liveliness lost), removed by an operator, and come back. The effective formation re-chains
// around the missing: a present robot follows its nearest present ancestor in the configured
// tree. If the root is missing, the first present orphan (in configured order) takes over the
// leader's trajectory and the other orphans follow it.
#include <optional>
#include <string>
#include <vector>

#include "convoy/control/trajectory.hpp"
#include "convoy/domain/assignment.hpp"

namespace convoy::supervisor {

struct ConfiguredRobot {
  int id = 0;
  std::optional<int> leader_id;           // empty for the root
  control::FormationReference formation;  // eta* to its leader
};

// A robot's assignment as found on the bus by a supervisor that (re)starts or takes over: from
// an Assignment sample (formation known) or from the robot's status (role, leader and epoch
// only).
struct KnownAssignment {
  int robot_id = 0;
  domain::Assignment assignment;
  bool formation_known = false;
};

struct AssignmentChange {
  int robot_id = 0;
  domain::Role old_role = domain::Role::kOut, new_role = domain::Role::kOut;
  int old_leader_id = 0, new_leader_id = 0;  // 0: none
  std::string Describe() const;              // e.g. "follower of 5 -> follower of 4"
};

class FormationPlan {
 public:
  // `robots` in configured order (leaders before their followers); validated by the scenario
  // loader (one root, no cycles, known leaders). All robots start present.
  FormationPlan(std::vector<ConfiguredRobot> robots, control::Trajectory leader_trajectory);

  // Each call returns what changed in the effective formation (empty if nothing did) and
  // bumps the epoch when something did. Unknown ids are ignored (and return no change).
  std::vector<AssignmentChange> MarkLost(int robot_id);
  std::vector<AssignmentChange> MarkPresent(int robot_id);
  std::vector<AssignmentChange> SetFormation(int robot_id, const control::FormationReference& ref);

  // Continues from a formation found on the bus instead of the configured one: a known robot
  // whose role is out is missing, any other present; known formations replace the configured
  // ones; the epoch becomes the highest known one (epochs never go back). Returns the robots
  // whose effective assignment differs from the known one or is unknown (they must be
  // re-published), after one more epoch bump if there are any. Unknown ids are ignored.
  std::vector<int> Adopt(const std::vector<KnownAssignment>& known);
  // One more epoch with nothing changed (a supervisor taking over re-publishes everything).
  void BumpEpoch() { ++epoch_; }

  // The present robots behind any of `changed` (following one of them, or a robot behind
  // one), in configured order, `changed` itself left out.
  std::vector<int> Behind(const std::vector<int>& changed) const;
  bool Knows(int robot_id) const { return Find(robot_id) != nullptr; }
  bool IsPresent(int robot_id) const;
  std::uint32_t epoch() const { return epoch_; }
  const std::vector<int>& robot_ids() const { return ids_; }

  // The effective assignment of one robot (role kOut when it is missing), with the epoch.
  domain::Assignment AssignmentOf(int robot_id) const;

 private:
  struct Slot {
    ConfiguredRobot config;
    bool present = true;
    domain::Role role = domain::Role::kOut;
    int leader_id = 0;
  };
  const Slot* Find(int robot_id) const;
  Slot* Find(int robot_id);
  std::vector<AssignmentChange> Recompute();

  std::vector<Slot> slots_;
  std::vector<int> ids_;
  control::Trajectory leader_trajectory_;
  std::uint32_t epoch_ = 1;
};

}  // namespace convoy::supervisor
