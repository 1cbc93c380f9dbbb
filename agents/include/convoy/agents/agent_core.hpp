#pragma once
// The pure core of one robot's agent: its role, its observer and its controller. The DDS agent
// process and the in-process simulation (`convoy sim`) run this same code, so a lockstep launch
// and a simulation of one scenario compute the same torques.
#include <cstdint>

#include "convoy/control/controller.hpp"
#include "convoy/control/trajectory.hpp"
#include "convoy/domain/assignment.hpp"
#include "convoy/domain/torque_answer.hpp"

namespace convoy::agents {

// Constant parameters: one controller per role, both built once so a role change at run time
// needs no allocation and no re-discretisation.
struct AgentParams {
  int robot_id = 0;
  control::ControllerParams leader;
  control::ControllerParams follower;
};

struct AgentStep {
  domain::Role role = domain::Role::kOut;
  control::ControlOutput control;                   // torques, errors, observer estimates, status
  control::Vec3 reference = control::Vec3::Zero();  // q*(t) (leader) or eta*(t) (follower)
};

class AgentCore {
 public:
  explicit AgentCore(AgentParams params);

  // A new assignment resets the controller state when the role or the leader changes (the old
  // observer estimates describe another error signal); a same-role update keeps it.
  void Assign(const domain::Assignment& assignment);
  const domain::Assignment& assignment() const { return assignment_; }
  const AgentParams& params() const { return params_; }

  // One control step at time t_s. `leader_pose` is ignored for a leader; a follower needs it.
  // A robot that is out of the convoy gets zero torque. No allocation, no throw.
  AgentStep Step(double t_s, const control::Vec3& own_pose, const control::Vec3& leader_pose,
                 double dt_s);
  // `steps` control steps whose measurements were lost: the observer of the role in force is
  // predicted across them with the torque last applied held (control::PredictStep). Out, or
  // before the first step: nothing. No allocation, no throw.
  void Predict(int steps);
  // The torque the plant applied over the interval after the last step, when it differs from
  // the one that step sent (control::CorrectAppliedTorque). Out: nothing. No allocation.
  void CorrectAppliedTorque(const control::Vec3& tau_nm);
  const control::ControllerState& state() const { return state_; }
  // The assignment's reference at t_s, without a step: q*(t) for a leader, eta*(t) for a
  // follower, zero when out.
  control::Vec3 ReferenceAt(double t_s) const;
  // The answer to the plant's poses of `tick`: the assignment in force (role, leader, epoch)
  // and, when a step ran, its torques, reference, estimates and status (its poses are the
  // caller's to fill: they are the measured ones the step used). Without a step: zero torque,
  // no status.
  domain::TorqueAnswer Answer(std::uint64_t tick, const AgentStep* step) const;

 private:
  // The controller parameters of the role in force (nullptr when out).
  const control::ControllerParams* ParamsInForce() const;

  AgentParams params_;
  domain::Assignment assignment_;
  control::ControllerState state_;
};

}  // namespace convoy::agents
