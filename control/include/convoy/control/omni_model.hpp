#pragma once
// Three-wheeled omnidirectional robot, Eq. 1-2 of Ramirez-Neria et al. 2023.
// q = (x, y, theta) in the world frame; M q'' = B(theta) tau + psi.
#include "convoy/control/types.hpp"

namespace convoy::control {

struct OmniParams {
  double mass_kg = 1.82;                // m
  double wheel_radius_m = 0.03;         // r
  double wheel_offset_rad = kPi / 6.0;  // delta: wheels at body angles delta, pi - delta, 3pi/2
  double center_to_wheel_m = 0.11;      // D
  double wheel_inertia_kgm2 = 3.06e-5;  // I_w
  double body_inertia_kgm2 = 0.0071;    // I_0
  double torque_limit_nm = 1.4;         // per-wheel saturation

  // Throws std::invalid_argument ("expected X, got Y") on a non-physical parameter.
  void Validate() const;
  bool operator==(const OmniParams&) const = default;
};

// A robot's OmniParams with what Eq. 1-2 need of them that does not change from step to step,
// derived once at construction so that a control step does no trigonometry or division for it
// (input_map.hpp). The parameters are read-only (params()): the derived values cannot go stale.
// With the wheels 120 degrees apart, B(theta) = J^T and B^-1 = J r^2 diag(2/3, 2/3, 1/(3 D^2))
// (InputMatrixInverse), J's rows (-sin(theta + phi_i), cos(theta + phi_i), D) / r, so the
// entries of M^-1 B and B^-1 M are the wheels' sines and cosines times four constants.
struct OmniConstants {
  OmniConstants() : OmniConstants(OmniParams{}) {}
  explicit OmniConstants(const OmniParams& p);

  const OmniParams& params() const { return params_; }  // what these were derived from

  Vec3 mass = Vec3::Zero();  // diagonal of M (Eq. 1): (m_xy, m_xy, m_theta)
  double sin_delta = 0.0;    // sin, cos of wheel_offset_rad (delta)
  double cos_delta = 0.0;
  double inverse_radius_per_m = 0.0;    // 1 / r
  double offset_per_radius = 0.0;       // D / r: the third column of J(theta)
  Vec3 b_inverse_scale = Vec3::Zero();  // r^2 (2/3, 2/3, 1/(3 D^2)): B^-1 = J diag(this)
  // M^-1 B: a wheel torque's share of the acceleration, 1 / (r m_xy) (times the wheel's sine
  // or cosine) and D / (r m_theta).
  double accel_per_torque_xy = 0.0;     // (m/s^2) / (N m)
  double accel_per_torque_theta = 0.0;  // (rad/s^2) / (N m)
  // B^-1 M: 2 r m_xy / 3 (times the wheel's sine or cosine) and r m_theta / (3 D).
  double torque_per_accel_xy = 0.0;     // (N m) / (m/s^2)
  double torque_per_accel_theta = 0.0;  // (N m) / (rad/s^2)

 private:
  OmniParams params_;
};

// Diagonal of the constant inertia matrix M (Eq. 1), from the kinetic energy
// 1/2 m (x'^2 + y'^2) + 1/2 I_0 theta'^2 + 1/2 I_w sum(omega_i^2):
// M = diag(m + 3 I_w / (2 r^2), m + 3 I_w / (2 r^2), I_0 + 3 I_w D^2 / r^2).
Vec3 MassDiagonal(const OmniParams& p);
Mat3 MassMatrix(const OmniParams& p);

// Wheel Jacobian: omega = J(theta) q' (wheel angular speeds), row i = [-sin(theta+phi_i),
// cos(theta+phi_i), D] / r.
Mat3 WheelJacobian(const OmniParams& p, double theta_rad);

// Input matrix B(theta) = J(theta)^T (Eq. 2): generalised force of the wheel torques.
Mat3 InputMatrix(const OmniParams& p, double theta_rad);

// B(theta)^-1 in closed form: with the wheels 120 degrees apart (delta = pi/6, as Validate
// requires), J^T J = diag(3/2, 3/2, 3 D^2) / r^2, so B^-1 = (J^T)^-1 = J r^2 diag(2/3, 2/3, 1/(3
// D^2)).
Mat3 InputMatrixInverse(const OmniParams& p, double theta_rad);
// The same from an already computed J(theta) (saves its sines and cosines).
Mat3 InputMatrixInverse(const OmniParams& p, const Mat3& wheel_jacobian);

// Eq. 2: q'' = M^-1 B(theta) tau + psi (psi: disturbance as an acceleration).
Vec3 Acceleration(const OmniParams& p, double theta_rad, const Vec3& tau_nm, const Vec3& psi);

// Clamps each wheel torque to +-limit. Returns true when any wheel was clamped. Branch-free
// (whether a wheel saturates changes from step to step); a NaN stays NaN and is not "clamped".
inline bool SaturateTorques(Vec3& tau_nm, double limit_nm) {
  bool clamped = false;
  for (int i = 0; i < 3; ++i) {
    const double tau = tau_nm[i];
    clamped |= (tau > limit_nm) | (tau < -limit_nm);
    tau_nm[i] = tau > limit_nm ? limit_nm : (tau < -limit_nm ? -limit_nm : tau);
  }
  return clamped;
}
// The wheel torques that would bring a robot moving at q_dot to rest within one step dt_s of
// Eq. 2 (psi = 0): tau = B(theta)^-1 (m .* (-q_dot / dt_s)), saturated at p.torque_limit_nm.
// What a motor board braking at full torque does (the plant's board timeout).
Vec3 StoppingTorque(const OmniParams& p, double theta_rad, const Vec3& q_dot, double dt_s);

}  // namespace convoy::control
