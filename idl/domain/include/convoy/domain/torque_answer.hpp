#pragma once
// An agent's answer to the plant's poses of one tick: the plain form of msg::WheelTorques
// (conversions in convoy/convert/wire.hpp). It carries everything of the step, so that the
// plant can apply it and the recorder can record it without seeing anything else.
#include <cstdint>
#include <optional>

#include "convoy/control/types.hpp"
#include "convoy/domain/enums.hpp"

namespace convoy::domain {

struct TorqueAnswer {
  int robot_id = 0;
  std::uint64_t tick = 0;
  control::Vec3 tau_nm = control::Vec3::Zero();
  Role role = Role::kOut;
  int leader_id = 0;  // followers: the robot followed; 0 otherwise
  std::uint32_t epoch = 0;
  std::optional<control::StepStatus> step_status;  // empty: no controller step ran
  bool saturated = false;
  control::Vec3 reference = control::Vec3::Zero();  // q* (leader) or eta* (follower)
  control::Vec3 z_hat = control::Vec3::Zero();      // disturbance estimate
  control::Vec3 e_hat2 = control::Vec3::Zero();     // error-rate estimate
  // The measured poses the answer is for: the robot's own, and the leader's the follower law
  // used (zero when none).
  control::Vec3 pose = control::Vec3::Zero();
  control::Vec3 leader_pose = control::Vec3::Zero();
};

}  // namespace convoy::domain
