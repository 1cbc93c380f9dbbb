// AgentLoop under loss (agent_loop.hpp): a late leader pose, a gap in the own poses.
#include <cstdint>

#include "convoy/agents/app/agent_loop.hpp"
#include "convoy/control/angles.hpp"

namespace convoy::agents {

control::Vec3 AgentLoop::LeaderPoseFor(std::uint64_t tick) {
  // Called with leader_.tick < tick: the leader's pose of this tick was lost or is late.
  const std::uint64_t age = tick - leader_.tick;
  ++status_.leader_late;
  status_.leader_age_ticks += age;
  const auto max_ticks = static_cast<std::uint64_t>(config_.max_leader_extrapolation_ticks);
  if (age > max_ticks || !leader_prev_.has || leader_prev_.tick >= leader_.tick ||
      leader_.tick - leader_prev_.tick > max_ticks) {
    return leader_.q;  // held: too old to extrapolate, or no velocity estimate
  }
  // Constant velocity from the two latest leader poses, over `age` ticks.
  control::Vec3 delta = leader_.q - leader_prev_.q;
  delta[2] = control::WrapAngle(delta[2]);
  ++status_.leader_extrapolated;
  return leader_.q +
         delta * (static_cast<double>(age) / static_cast<double>(leader_.tick - leader_prev_.tick));
}

void AgentLoop::CorrectAppliedTorque() {
  if (!own_.applied_tau_nm || !answered_any_ || own_.tick <= answered_tick_) return;
  const bool braking = status_.mode == domain::AgentMode::kSafeStop;
  if (braking && !brake_assigned_) return;  // the brake starts afresh anyway
  AgentCore& core = braking ? brake_ : core_;
  const control::Vec3& tau = *own_.applied_tau_nm;
  // The board never applies more than the limit (its brake included); anything else is not a
  // torque this robot's plant applied.
  const double limit_nm = core.params().follower.robot.params().torque_limit_nm;
  if (!tau.allFinite() || tau.cwiseAbs().maxCoeff() > limit_nm * (1.0 + 1e-9)) {
    ++status_.applied_rejected;
    return;
  }
  if (tau != core.state().tau_applied_nm) ++status_.applied_corrections;
  core.CorrectAppliedTorque(tau);
}

void AgentLoop::BridgeGap() {
  if (!answered_any_ || own_.tick <= answered_tick_ + 1) return;
  // Samples of ticks answered_tick_ + 1 .. own_.tick - 1 were lost: that many control steps
  // passed with the last torque held (the plant's zero-order hold). The last step already
  // advanced the observer to answered_tick_ + 1; predict the rest without a measurement.
  const std::uint64_t lost = own_.tick - answered_tick_ - 1;
  ++status_.gaps;
  const bool braking = status_.mode == domain::AgentMode::kSafeStop;
  if (braking && !brake_assigned_) return;  // the brake starts afresh anyway
  if (lost > static_cast<std::uint64_t>(config_.max_gap_ticks)) {
    ++status_.observer_restarts;  // too long to trust the model: restart on this measurement
    if (braking) {
      brake_assigned_ = false;
    } else {
      RestartController();
    }
    return;
  }
  (braking ? brake_ : core_).Predict(static_cast<int>(lost));
  status_.predicted_ticks += lost;
}

}  // namespace convoy::agents
