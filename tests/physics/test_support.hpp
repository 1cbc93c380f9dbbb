#pragma once
// Helpers shared by the plant tests.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>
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

// An inactive (ROLE_OUT) robot 0 moving at 0.5 m/s under a constant disturbance psi, next to
// a robot 1 at the same speed given zero torque: robot 0 must come to rest within 1 s and then
// creep at about |psi| dt (< 5 cm in 9 s), while robot 1 coasts and drifts (> 2 m). `make`
// builds the plant from its parameters and initial states.
template <typename MakePlant>
void ExpectInactiveRobotBrakesToStandstillAndHolds(MakePlant make) {
  const OmniParams p;
  RobotState moving = At(0, 0);
  moving.q_dot = Vec3(0.5, -0.3, 0.2);
  RobotState coasting = At(5, 0);
  coasting.q_dot = moving.q_dot;
  auto plant = make(std::vector<OmniParams>{p, p}, std::vector<RobotState>{moving, coasting});
  plant.SetActive(0, false);
  const std::vector<Vec3> tau(2, Vec3::Zero()), psi(2, Vec3(0.2, 0.1, 0.0));
  const double dt_s = 0.01;
  for (int k = 0; k < 100; ++k) plant.Step(tau, psi, dt_s);  // 1 s
  const Vec3 braked_at = plant.state(0).q;
  const Vec3 coasting_at = plant.state(1).q;
  const Vec3 braked_speed = plant.state(0).q_dot;
  EXPECT_LT(braked_speed.head<2>().norm(), 0.01);
  for (int k = 0; k < 900; ++k) plant.Step(tau, psi, dt_s);  // 9 s more
  const Vec3 held = plant.state(0).q - braked_at;
  const Vec3 drifted = plant.state(1).q - coasting_at;
  const double held_m = held.head<2>().norm();
  const double drifted_m = drifted.head<2>().norm();
  std::printf("braked robot moved %.4f m in 9 s, the unbraked one %.2f m\n", held_m, drifted_m);
  EXPECT_LT(held_m, 0.05);
  EXPECT_GT(drifted_m, 2.0);
}

}  // namespace convoy::physics::testing
