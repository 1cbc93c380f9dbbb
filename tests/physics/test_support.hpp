#pragma once
// Helpers shared by the plant tests.
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/LU>

#include "convoy/control/omni_model.hpp"
#include "convoy/physics/plant.hpp"

namespace convoy::physics::testing {

using control::Mat3;
using control::OmniParams;
using control::Vec3;

// Wheel torques that produce the generalised force `force` (world frame, Eq. 2) at theta.
inline Vec3 TorquesFor(const OmniParams& p, double theta_rad, const Vec3& force) {
  return control::InputMatrix(p, theta_rad).inverse() * force;
}

inline RobotState At(double x_m, double y_m, double theta_rad = 0.0) {
  RobotState s;
  s.q = Vec3(x_m, y_m, theta_rad);
  return s;
}

inline double KineticEnergy(const OmniParams& p, const RobotState& s) {
  return 0.5 * s.q_dot.dot(control::MassDiagonal(p).cwiseProduct(s.q_dot));
}

// What a config's Validate() says: the field its ConfigError names ("" when it accepts the
// config), and that error's problem and what().
struct Verdict {
  std::string field, problem, what;
};
template <typename Config>
Verdict Validated(const Config& config) {
  try {
    config.Validate();
  } catch (const ConfigError& error) {
    return {error.field(), error.problem(), error.what()};
  }
  return {};
}

}  // namespace convoy::physics::testing
