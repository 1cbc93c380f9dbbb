#pragma once
// One robot at one tick of a run, as the run accounts for it (run::RunAccount) and its sinks
// write it: ticks.csv, the run record's RobotTick (conversions in convoy/convert/record.hpp).
#include <optional>

#include "convoy/control/types.hpp"
#include "convoy/domain/enums.hpp"

namespace convoy::domain {

struct RobotTick {
  double t_s = 0.0;
  int robot_id = 0;
  Role role = Role::kOut;
  int leader_id = 0;                                // 0 when none
  control::Vec3 q = control::Vec3::Zero();          // pose (x_m, y_m, theta_rad): true or measured
  control::Vec3 reference = control::Vec3::Zero();  // q* (leader) or eta* (follower)
  control::Vec3 error = control::Vec3::Zero();      // of q against the reference, angles wrapped
  control::Vec3 tau_nm = control::Vec3::Zero();
  control::Vec3 z_hat = control::Vec3::Zero();   // disturbance estimate
  control::Vec3 e_hat2 = control::Vec3::Zero();  // error-rate estimate
  bool saturated = false;
  std::optional<control::StepStatus> status = control::StepStatus::kOk;  // empty: no step ran
};

}  // namespace convoy::domain
