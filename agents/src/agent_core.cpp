#include "convoy/agents/agent_core.hpp"

#include <utility>

namespace convoy::agents {

AgentCore::AgentCore(AgentParams params) : params_(std::move(params)) {}

void AgentCore::Assign(const domain::Assignment& assignment) {
  const bool same_loop =
      assignment.role == assignment_.role &&
      (assignment.role != domain::Role::kFollower || assignment.leader_id == assignment_.leader_id);
  if (!same_loop) state_ = control::ControllerState{};
  assignment_ = assignment;
}

AgentStep AgentCore::Step(double t_s, const control::Vec3& own_pose,
                          const control::Vec3& leader_pose, double dt_s) {
  AgentStep step;
  step.role = assignment_.role;
  switch (assignment_.role) {
    case domain::Role::kLeader: {
      step.reference = ReferenceAt(t_s);
      step.control = control::LeaderStep(params_.leader, state_, own_pose, step.reference, dt_s);
      break;
    }
    case domain::Role::kFollower: {
      step.reference = ReferenceAt(t_s);
      step.control = control::FollowerStep(params_.follower, state_, leader_pose, own_pose,
                                           step.reference, dt_s);
      break;
    }
    case domain::Role::kOut:
      break;
  }
  return step;
}

control::Vec3 AgentCore::ReferenceAt(double t_s) const {
  switch (assignment_.role) {
    case domain::Role::kLeader:
      return control::Evaluate(assignment_.trajectory, t_s).q;
    case domain::Role::kFollower:
      return control::Evaluate(assignment_.formation, t_s);
    case domain::Role::kOut:
      break;
  }
  return control::Vec3::Zero();
}

}  // namespace convoy::agents
