#include "convoy/control/omni_model.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace convoy::control {
namespace {

void RequirePositive(const char* name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream message;
    message << "robot parameter " << name << ": expected a finite value > 0, got " << value;
    throw std::invalid_argument(message.str());
  }
}

}  // namespace

const char* ToString(StepStatus status) {
  switch (status) {
    case StepStatus::kOk:
      return "ok";
    case StepStatus::kInvalidMeasurement:
      return "invalid_measurement";
    case StepStatus::kDegenerateGeometry:
      return "degenerate_geometry";
    case StepStatus::kStepMismatch:
      return "step_mismatch";
  }
  return "unknown";
}

void OmniParams::Validate() const {
  RequirePositive("mass_kg", mass_kg);
  RequirePositive("wheel_radius_m", wheel_radius_m);
  RequirePositive("center_to_wheel_m", center_to_wheel_m);
  RequirePositive("wheel_inertia_kgm2", wheel_inertia_kgm2);
  RequirePositive("body_inertia_kgm2", body_inertia_kgm2);
  RequirePositive("torque_limit_nm", torque_limit_nm);
  // Wheels at delta, pi - delta, 3pi/2: only delta = pi/6 puts them 120 degrees apart, and only
  // then is M of Eq. 1 constant and diagonal (otherwise sum_i J_i^T J_i depends on theta).
  if (!(std::abs(wheel_offset_rad - kPi / 6.0) <= 1e-9)) {
    std::ostringstream message;
    message << "robot parameter wheel_offset_rad: expected pi/6 = 0.5235987755982988 (wheels "
               "120 degrees apart, for which the model's inertia matrix M is diagonal), got "
            << wheel_offset_rad;
    throw std::invalid_argument(message.str());
  }
}

Vec3 MassDiagonal(const OmniParams& p) {
  const double r2 = p.wheel_radius_m * p.wheel_radius_m;
  const double translational = p.mass_kg + 3.0 * p.wheel_inertia_kgm2 / (2.0 * r2);
  const double rotational = p.body_inertia_kgm2 + 3.0 * p.wheel_inertia_kgm2 * p.center_to_wheel_m *
                                                      p.center_to_wheel_m / r2;
  return Vec3(translational, translational, rotational);
}

Mat3 MassMatrix(const OmniParams& p) { return MassDiagonal(p).asDiagonal(); }

OmniConstants::OmniConstants(const OmniParams& p)
    : mass(MassDiagonal(p)),
      sin_delta(std::sin(p.wheel_offset_rad)),
      cos_delta(std::cos(p.wheel_offset_rad)),
      inverse_radius_per_m(1.0 / p.wheel_radius_m),
      offset_per_radius(p.center_to_wheel_m * inverse_radius_per_m),
      params_(p) {
  // As WheelJacobian (1 / r, D / r) and InputMatrixInverse (its scale) compute them.
  const double r2 = p.wheel_radius_m * p.wheel_radius_m;
  const double dd = p.center_to_wheel_m * p.center_to_wheel_m;
  b_inverse_scale = Vec3(2.0 * r2 / 3.0, 2.0 * r2 / 3.0, r2 / (3.0 * dd));
  accel_per_torque_xy = inverse_radius_per_m / mass[0];
  accel_per_torque_theta = offset_per_radius / mass[2];
  torque_per_accel_xy = inverse_radius_per_m * b_inverse_scale[0] * mass[0];
  torque_per_accel_theta = offset_per_radius * b_inverse_scale[2] * mass[2];
}

Mat3 WheelJacobian(const OmniParams& p, double theta_rad) {
  // Wheels at phi = delta, pi - delta, 3 pi / 2. By the angle-addition formulas only sin/cos of
  // theta and delta are needed (two libm calls instead of six; this is on the control path):
  //   sin(theta + delta),      cos(theta + delta)
  //   sin(theta + pi - delta) = sin(delta - theta),  cos(theta + pi - delta) = -cos(delta - theta)
  //   sin(theta + 3 pi / 2)   = -cos(theta),         cos(theta + 3 pi / 2)   = sin(theta)
  const double st = std::sin(theta_rad), ct = std::cos(theta_rad);
  const double sd = std::sin(p.wheel_offset_rad), cd = std::cos(p.wheel_offset_rad);
  const double sin_sum = st * cd + ct * sd, cos_sum = ct * cd - st * sd;    // theta + delta
  const double sin_diff = sd * ct - cd * st, cos_diff = cd * ct + sd * st;  // delta - theta
  const double d = p.center_to_wheel_m, inv_r = 1.0 / p.wheel_radius_m;
  Mat3 jacobian;
  jacobian << -sin_sum, cos_sum, d,  //
      -sin_diff, -cos_diff, d,       //
      ct, st, d;
  return jacobian * inv_r;
}

Mat3 InputMatrix(const OmniParams& p, double theta_rad) {
  return WheelJacobian(p, theta_rad).transpose();
}

Mat3 InputMatrixInverse(const OmniParams& p, const Mat3& wheel_jacobian) {
  const double r2 = p.wheel_radius_m * p.wheel_radius_m;
  const double dd = p.center_to_wheel_m * p.center_to_wheel_m;
  const Vec3 scale(2.0 * r2 / 3.0, 2.0 * r2 / 3.0, r2 / (3.0 * dd));
  return wheel_jacobian * scale.asDiagonal();
}

Mat3 InputMatrixInverse(const OmniParams& p, double theta_rad) {
  return InputMatrixInverse(p, WheelJacobian(p, theta_rad));
}

Vec3 Acceleration(const OmniParams& p, double theta_rad, const Vec3& tau_nm, const Vec3& psi) {
  return (InputMatrix(p, theta_rad) * tau_nm).cwiseQuotient(MassDiagonal(p)) + psi;
}

Vec3 StoppingTorque(const OmniParams& p, double theta_rad, const Vec3& q_dot, double dt_s) {
  const Vec3 wanted_acceleration = -q_dot / dt_s;
  Vec3 tau_nm =
      InputMatrixInverse(p, theta_rad) * MassDiagonal(p).cwiseProduct(wanted_acceleration);
  SaturateTorques(tau_nm, p.torque_limit_nm);
  return tau_nm;
}

}  // namespace convoy::control
