#include "convoy/agents/agent_core.hpp"

#include <utility>

namespace convoy::agents {

const char* ToString(Role role) {
  switch (role) {
    case Role::kLeader:
      return "leader";
    case Role::kFollower:
      return "follower";
    case Role::kOut:
      return "out";
  }
  return "unknown";
}

AgentCore::AgentCore(AgentParams params) : params_(std::move(params)) {}

void AgentCore::Assign(const Assignment& assignment) {
  const bool same_loop =
      assignment.role == assignment_.role &&
      (assignment.role != Role::kFollower || assignment.leader_id == assignment_.leader_id);
  if (!same_loop) state_ = control::ControllerState{};
  assignment_ = assignment;
}

AgentStep AgentCore::Step(double t_s, const control::Vec3& own_pose,
                          const control::Vec3& leader_pose, double dt_s) {
  AgentStep step;
  step.role = assignment_.role;
  switch (assignment_.role) {
    case Role::kLeader: {
      step.reference = ReferenceAt(t_s);
      step.control = control::LeaderStep(params_.leader, state_, own_pose, step.reference, dt_s);
      break;
    }
    case Role::kFollower: {
      step.reference = ReferenceAt(t_s);
      step.control = control::FollowerStep(params_.follower, state_, leader_pose, own_pose,
                                           step.reference, dt_s);
      break;
    }
    case Role::kOut:
      break;
  }
  return step;
}

control::Vec3 AgentCore::ReferenceAt(double t_s) const {
  switch (assignment_.role) {
    case Role::kLeader:
      return control::Evaluate(assignment_.trajectory, t_s).q;
    case Role::kFollower:
      return control::Evaluate(assignment_.formation, t_s);
    case Role::kOut:
      break;
  }
  return control::Vec3::Zero();
}

}  // namespace convoy::agents
