#include "convoy/run/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "convoy/control/angles.hpp"
#include "convoy/control/formation.hpp"

namespace convoy::run {

using control::Vec3;
using control::WrapAngle;

Vec3 LeaderError(const Vec3& q, const Vec3& q_reference) {
  Vec3 e = q - q_reference;  // Eq. 9
  e[2] = WrapAngle(e[2]);
  return e;
}

Vec3 FollowerError(const Vec3& q_leader, const Vec3& q, const Vec3& eta_reference) {
  Vec3 e = control::FormationCoordinates(q_leader, q) - eta_reference;  // Eq. 16
  e[1] = WrapAngle(e[1]);
  e[2] = WrapAngle(e[2]);
  return e;
}

void RobotMetrics::Add(double t_s, double dt_s, domain::Role role, std::optional<int> leader_id,
                       const Vec3& error, const Vec3& tau_nm, const Vec3& z_hat, bool saturated) {
  role_ = role;
  leader_id_ = leader_id;
  ++ticks_;
  if (saturated) ++saturated_ticks_;
  j_tau_ += tau_nm.squaredNorm() * dt_s;
  j_z_hat_ += z_hat.squaredNorm() * dt_s;
  const bool in_window = t_s >= window_start_s_;
  if (role == domain::Role::kFollower) {
    ++follower_ticks_;
    j_e_d_ += error[0] * error[0] * dt_s;
    j_e_alpha_theta_ += (error[1] * error[1] + error[2] * error[2]) * dt_s;
    if (in_window) {
      ++window_follower_ticks_;
      window_sum_e_d2_ += error[0] * error[0];
      window_max_e_alpha_ = std::max(window_max_e_alpha_, std::abs(error[1]));
      window_max_e_theta_ = std::max(window_max_e_theta_, std::abs(error[2]));
    }
  } else if (role == domain::Role::kLeader) {
    ++leader_ticks_;
    const double e_q2 = error[0] * error[0] + error[1] * error[1];
    j_e_q_ += e_q2 * dt_s;
    if (in_window) {
      ++window_leader_ticks_;
      window_sum_e_q2_ += e_q2;
      window_max_e_theta_ = std::max(window_max_e_theta_, std::abs(error[2]));
    }
  }
}

RobotSummary RobotMetrics::Summary() const {
  RobotSummary s;
  s.id = id_;
  s.role = role_;
  s.leader_id = leader_id_;
  s.j_tau = j_tau_;
  s.j_z_hat = j_z_hat_;
  s.max_abs_e_theta_last10s_rad = window_max_e_theta_;
  s.saturated_fraction = ticks_ > 0 ? static_cast<double>(saturated_ticks_) / ticks_ : 0.0;
  if (follower_ticks_ > 0) {
    s.j_e_d = j_e_d_;
    s.j_e_alpha_theta = j_e_alpha_theta_;
  }
  if (window_follower_ticks_ > 0) {
    s.rms_e_d_last10s_m = std::sqrt(window_sum_e_d2_ / window_follower_ticks_);
    s.max_abs_e_alpha_last10s_rad = window_max_e_alpha_;
  }
  if (leader_ticks_ > 0) s.j_e_q = j_e_q_;
  if (window_leader_ticks_ > 0)
    s.rms_e_q_last10s_m = std::sqrt(window_sum_e_q2_ / window_leader_ticks_);
  return s;
}

}  // namespace convoy::run
