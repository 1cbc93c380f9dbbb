#pragma once
// Performance indices of a run (the paper's Fig. 6-7, 20-21), accumulated tick by tick from the
// true poses: J(e_d) = int e_d^2 dt, J(e_alpha, e_theta) = int (e_alpha^2 + e_theta^2) dt,
// J(tau) = int sum_i tau_i^2 dt, J(z_hat) = int sum z_hat^2 dt; for the convoy leader
// J(e_q) = int (e_x^2 + e_y^2) dt (position tracking error).
#include <optional>
#include <string>
#include <vector>

#include "convoy/control/types.hpp"
#include "convoy/domain/assignment.hpp"

namespace convoy::run {

// One robot's figures for summary.json; what does not apply to its role is empty (null).
struct RobotSummary {
  int id = 0;
  domain::Role role = domain::Role::kOut;
  std::optional<int> leader_id;
  std::optional<double> j_e_d, j_e_alpha_theta, j_e_q;
  double j_tau = 0.0, j_z_hat = 0.0;
  std::optional<double> rms_e_d_last10s_m, max_abs_e_alpha_last10s_rad, rms_e_q_last10s_m;
  double max_abs_e_theta_last10s_rad = 0.0;
  double saturated_fraction = 0.0;
};

// Leader error q - q* and follower error eta - eta* from true poses, angles wrapped.
control::Vec3 LeaderError(const control::Vec3& q, const control::Vec3& q_reference);
control::Vec3 FollowerError(const control::Vec3& q_leader, const control::Vec3& q,
                            const control::Vec3& eta_reference);

class RobotMetrics {
 public:
  // `window_start_s`: start of the steady-state window (the last 10 s of the run).
  RobotMetrics(int id, double window_start_s) : id_(id), window_start_s_(window_start_s) {}

  // Adds one tick of length dt_s. `error` as returned by LeaderError / FollowerError.
  void Add(double t_s, double dt_s, domain::Role role, std::optional<int> leader_id,
           const control::Vec3& error, const control::Vec3& tau_nm, const control::Vec3& z_hat,
           bool saturated);
  RobotSummary Summary() const;

 private:
  int id_;
  double window_start_s_;
  domain::Role role_ = domain::Role::kOut;  // the role at the last tick
  std::optional<int> leader_id_;
  long ticks_ = 0, saturated_ticks_ = 0, leader_ticks_ = 0, follower_ticks_ = 0;
  double j_e_d_ = 0, j_e_alpha_theta_ = 0, j_e_q_ = 0, j_tau_ = 0, j_z_hat_ = 0;
  long window_follower_ticks_ = 0, window_leader_ticks_ = 0;
  double window_sum_e_d2_ = 0, window_max_e_alpha_ = 0, window_max_e_theta_ = 0,
         window_sum_e_q2_ = 0;
};

}  // namespace convoy::run
