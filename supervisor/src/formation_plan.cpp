#include "convoy/supervisor/formation_plan.hpp"

#include <algorithm>
#include <utility>

namespace convoy::supervisor {
namespace {

std::string RoleText(domain::Role role, int leader_id) {
  if (role == domain::Role::kFollower) return "follower of " + std::to_string(leader_id);
  return domain::ToString(role);
}

}  // namespace

std::string AssignmentChange::Describe() const {
  return RoleText(old_role, old_leader_id) + " -> " + RoleText(new_role, new_leader_id);
}

FormationPlan::FormationPlan(std::vector<ConfiguredRobot> robots,
                             control::Trajectory leader_trajectory)
    : leader_trajectory_(std::move(leader_trajectory)) {
  for (ConfiguredRobot& robot : robots) {
    ids_.push_back(robot.id);
    slots_.push_back(Slot{std::move(robot)});
  }
  Recompute();
  epoch_ = 1;
}

const FormationPlan::Slot* FormationPlan::Find(int robot_id) const {
  for (const Slot& slot : slots_) {
    if (slot.config.id == robot_id) return &slot;
  }
  return nullptr;
}

FormationPlan::Slot* FormationPlan::Find(int robot_id) {
  return const_cast<Slot*>(std::as_const(*this).Find(robot_id));
}

bool FormationPlan::IsPresent(int robot_id) const {
  const Slot* slot = Find(robot_id);
  return slot != nullptr && slot->present;
}

std::vector<AssignmentChange> FormationPlan::MarkLost(int robot_id) {
  Slot* slot = Find(robot_id);
  if (slot == nullptr || !slot->present) return {};
  slot->present = false;
  return Recompute();
}

std::vector<AssignmentChange> FormationPlan::MarkPresent(int robot_id) {
  Slot* slot = Find(robot_id);
  if (slot == nullptr || slot->present) return {};
  slot->present = true;
  return Recompute();
}

std::vector<AssignmentChange> FormationPlan::SetFormation(int robot_id,
                                                          const control::FormationReference& ref) {
  Slot* slot = Find(robot_id);
  if (slot == nullptr) return {};
  slot->config.formation = ref;
  ++epoch_;  // the reference is part of the assignment: agents must see a new epoch
  return {AssignmentChange{robot_id, slot->role, slot->role, slot->leader_id, slot->leader_id}};
}

std::vector<int> FormationPlan::Adopt(const std::vector<KnownAssignment>& known) {
  std::uint32_t max_epoch = epoch_;
  for (const KnownAssignment& robot : known) {
    Slot* slot = Find(robot.robot_id);
    if (slot == nullptr) continue;
    max_epoch = std::max(max_epoch, robot.assignment.epoch);
    slot->present = robot.assignment.role != domain::Role::kOut;
    if (robot.formation_known && robot.assignment.role == domain::Role::kFollower) {
      slot->config.formation = robot.assignment.formation;
    }
  }
  Recompute();
  epoch_ = max_epoch;
  std::vector<int> differing;
  for (const Slot& slot : slots_) {
    const auto it = std::find_if(known.begin(), known.end(), [&](const KnownAssignment& robot) {
      return robot.robot_id == slot.config.id;
    });
    const bool same =
        it != known.end() && it->assignment.role == slot.role &&
        (slot.role != domain::Role::kFollower || it->assignment.leader_id == slot.leader_id);
    if (!same) differing.push_back(slot.config.id);
  }
  if (!differing.empty()) ++epoch_;
  return differing;
}

std::vector<AssignmentChange> FormationPlan::Recompute() {
  // Configured order has leaders before followers, so one pass sees every ancestor first.
  int acting_root = 0;
  std::vector<AssignmentChange> changes;
  for (Slot& slot : slots_) {
    domain::Role role = domain::Role::kOut;
    int leader = 0;
    if (slot.present) {
      std::optional<int> ancestor = slot.config.leader_id;
      while (ancestor && !Find(*ancestor)->present) ancestor = Find(*ancestor)->config.leader_id;
      if (ancestor) {
        role = domain::Role::kFollower;
        leader = *ancestor;
      } else if (acting_root == 0) {
        role = domain::Role::kLeader;
        acting_root = slot.config.id;
      } else {
        role = domain::Role::kFollower;  // another orphan: follow the acting root
        leader = acting_root;
      }
    }
    if (role != slot.role || leader != slot.leader_id) {
      changes.push_back(AssignmentChange{slot.config.id, slot.role, role, slot.leader_id, leader});
      slot.role = role;
      slot.leader_id = leader;
    }
  }
  if (!changes.empty()) ++epoch_;
  return changes;
}

std::vector<int> FormationPlan::Behind(const std::vector<int>& changed) const {
  // Configured order has leaders before followers (also effective ones: an ancestor).
  std::vector<int> affected = changed;
  std::vector<int> behind;
  const auto in = [](const std::vector<int>& ids, int id) {
    return std::find(ids.begin(), ids.end(), id) != ids.end();
  };
  for (const Slot& slot : slots_) {
    if (!slot.present || slot.role != domain::Role::kFollower || in(affected, slot.config.id) ||
        !in(affected, slot.leader_id)) {
      continue;
    }
    affected.push_back(slot.config.id);
    behind.push_back(slot.config.id);
  }
  return behind;
}

domain::Assignment FormationPlan::AssignmentOf(int robot_id) const {
  domain::Assignment assignment;
  assignment.epoch = epoch_;
  const Slot* slot = Find(robot_id);
  if (slot == nullptr) return assignment;
  assignment.role = slot->role;
  assignment.leader_id = slot->leader_id;
  if (slot->role == domain::Role::kLeader) assignment.trajectory = leader_trajectory_;
  assignment.formation = slot->config.formation;
  return assignment;
}

}  // namespace convoy::supervisor
