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

const control::ControllerParams* AgentCore::ParamsInForce() const {
  switch (assignment_.role) {
    case domain::Role::kLeader:
      return &params_.leader;
    case domain::Role::kFollower:
      return &params_.follower;
    case domain::Role::kOut:
      break;
  }
  return nullptr;
}

void AgentCore::Predict(int steps) {
  if (const control::ControllerParams* params = ParamsInForce()) {
    control::PredictStep(*params, state_, steps);
  }
}

void AgentCore::CorrectAppliedTorque(const control::Vec3& tau_nm) {
  if (const control::ControllerParams* params = ParamsInForce()) {
    control::CorrectAppliedTorque(*params, state_, tau_nm);
  }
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

domain::TorqueAnswer AgentCore::Answer(std::uint64_t tick, const AgentStep* step) const {
  domain::TorqueAnswer answer;
  answer.robot_id = params_.robot_id;
  answer.tick = tick;
  answer.role = assignment_.role;
  answer.leader_id = assignment_.role == domain::Role::kFollower ? assignment_.leader_id : 0;
  answer.epoch = assignment_.epoch;
  if (step != nullptr) {
    answer.tau_nm = step->control.tau_nm;
    answer.step_status = step->control.status;
    answer.saturated = step->control.saturated;
    answer.reference = step->reference;
    answer.z_hat = step->control.z_hat;
    answer.e_hat2 = step->control.e_hat2;
  }
  return answer;
}

}  // namespace convoy::agents
