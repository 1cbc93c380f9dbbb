#pragma once
// The input map of a controller's error dynamics, e'' = G tau + Psi, and its inverse, from the
// sine and cosine of one angle; no matrix is built and none is inverted:
//   leader   (Eq. 9):  G = M^-1 B(theta),         G^-1 = B(theta)^-1 M          (Eq. 14)
//   follower (Eq. 16): G = A_F M^-1 B(theta_F),   G^-1 = B(theta_F)^-1 M A_F^-1 (Eq. 21)
// Wheel i sits at body angle phi_i (delta, pi - delta, 3 pi / 2); write s_i(x) = sin(x + phi_i),
// c_i(x) = cos(x + phi_i). J(theta)'s rows are (-s_i(theta), c_i(theta), D) / r (WheelJacobian),
// B = J^T and B^-1 = J r^2 diag(2/3, 2/3, 1/(3 D^2)) (InputMatrixInverse).
// tests/control/input_map_test.cpp holds both maps against the matrix products of Eq. 2 and 7
// and their numerical inverses.
#include "convoy/control/omni_model.hpp"
#include "convoy/control/types.hpp"

namespace convoy::control {

// s_i(x), c_i(x) from sin(x), cos(x) by angle addition, as WheelJacobian computes them:
// sin(x + pi - delta) = sin(delta - x), cos(x + pi - delta) = -cos(delta - x),
// sin(x + 3 pi / 2) = -cos(x), cos(x + 3 pi / 2) = sin(x).
struct WheelAngles {
  Vec3 sin, cos;
};
inline WheelAngles WheelAnglesOf(const OmniConstants& robot, double sin_x, double cos_x) {
  const double sx = sin_x, cx = cos_x, sd = robot.sin_delta, cd = robot.cos_delta;
  return {Vec3(sx * cd + cx * sd, sd * cx - cd * sx, -cx),
          Vec3(cx * cd - sx * sd, -(cd * cx + sd * sx), sx)};
}

// The leader's map: the entries of J(theta) (as WheelJacobian), B = J^T and B^-1 M, each
// product summed in the order of Eigen's fixed-size 3x3 product (rows 0 and 1 left to right,
// row 2 as t0 + (t1 + t2)): bitwise what Acceleration and InputMatrixInverse give.
class LeaderInputMap {
 public:
  LeaderInputMap(const OmniConstants& robot, double sin_theta, double cos_theta) : k_(robot) {
    const WheelAngles w = WheelAnglesOf(robot, sin_theta, cos_theta);
    const double inv_r = robot.inverse_radius_per_m;
    for (int i = 0; i < 3; ++i) {
      j0_[i] = -w.sin[i] * inv_r;
      j1_[i] = w.cos[i] * inv_r;
    }
  }
  // G tau = M^-1 B tau (Eq. 2, 9).
  Vec3 Apply(const Vec3& tau) const {
    const double j2 = k_.offset_per_radius;
    return Vec3((j0_[0] * tau[0] + j0_[1] * tau[1] + j0_[2] * tau[2]) / k_.mass[0],
                (j1_[0] * tau[0] + j1_[1] * tau[1] + j1_[2] * tau[2]) / k_.mass[1],
                (j2 * tau[0] + (j2 * tau[1] + j2 * tau[2])) / k_.mass[2]);
  }
  // G^-1 v = B^-1 M v (Eq. 14).
  Vec3 Inverse(const Vec3& v) const {
    const Vec3& scale = k_.b_inverse_scale;
    const double w0 = k_.mass[0] * v[0], w1 = k_.mass[1] * v[1], w2 = k_.mass[2] * v[2];
    const double b2 = k_.offset_per_radius * scale[2];
    return Vec3(j0_[0] * scale[0] * w0 + j1_[0] * scale[1] * w1 + b2 * w2,
                j0_[1] * scale[0] * w0 + j1_[1] * scale[1] * w1 + b2 * w2,
                j0_[2] * scale[0] * w0 + (j1_[2] * scale[1] * w1 + b2 * w2));
  }

 private:
  const OmniConstants& k_;
  Vec3 j0_, j1_;  // the first two columns of J(theta); the third is D / r
};

// The follower's map in closed form. A_F (Eq. 7) rotates the first two rows of M^-1 B(theta_F)
// by the bearing beta, and theta_F - beta = alpha: by angle addition
// cos(beta) s_i(theta) - sin(beta) c_i(theta) = s_i(alpha) and
// sin(beta) s_i(theta) + cos(beta) c_i(theta) = c_i(alpha). With g = 1 / (r m_xy),
// g_theta = D / (r m_theta), h = 2 r m_xy / 3, h_theta = r m_theta / (3 D) (OmniConstants):
//   (G tau)_0 = g s(alpha).tau,  (G tau)_1 = (g / d) c(alpha).tau + g_theta sum(tau),
//   (G tau)_2 = g_theta sum(tau),
//   (G^-1 v)_i = h s_i(alpha) v_0 + h d c_i(alpha) (v_1 - v_2) + h_theta v_2.
class FollowerInputMap {
 public:
  // d_m > 0: distance to the leader; alpha = theta_F - beta by its sine and cosine (Eq. 3-5).
  FollowerInputMap(const OmniConstants& robot, double d_m, double sin_alpha, double cos_alpha)
      : w_(WheelAnglesOf(robot, sin_alpha, cos_alpha)),
        g_(robot.accel_per_torque_xy),
        g_over_d_(robot.accel_per_torque_xy / d_m),
        g_theta_(robot.accel_per_torque_theta),
        h_(robot.torque_per_accel_xy),
        h_d_(robot.torque_per_accel_xy * d_m),
        h_theta_(robot.torque_per_accel_theta) {}
  // G tau = A_F M^-1 B tau (Eq. 8, 16).
  Vec3 Apply(const Vec3& tau) const {
    const double sum = tau[0] + tau[1] + tau[2];
    const double along_s = w_.sin[0] * tau[0] + w_.sin[1] * tau[1] + w_.sin[2] * tau[2];
    const double along_c = w_.cos[0] * tau[0] + w_.cos[1] * tau[1] + w_.cos[2] * tau[2];
    const double theta = g_theta_ * sum;
    return Vec3(g_ * along_s, g_over_d_ * along_c + theta, theta);
  }
  // G^-1 v = B^-1 M A_F^-1 v (Eq. 21).
  Vec3 Inverse(const Vec3& v) const {
    const double a = h_ * v[0], b = h_d_ * (v[1] - v[2]), c = h_theta_ * v[2];
    return Vec3(w_.sin[0] * a + w_.cos[0] * b + c, w_.sin[1] * a + w_.cos[1] * b + c,
                w_.sin[2] * a + w_.cos[2] * b + c);
  }

 private:
  WheelAngles w_;  // s_i(alpha), c_i(alpha)
  double g_, g_over_d_, g_theta_, h_, h_d_, h_theta_;
};

}  // namespace convoy::control
