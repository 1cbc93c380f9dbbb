#pragma once
// Shared helpers of the control tests: the paper's Section 5.1 disturbances, a fine RK4
// integration of the plant (Eq. 2) and seeded random draws.
#include <cmath>
#include <random>

#include "convoy/control/omni_model.hpp"
#include "convoy/control/types.hpp"

namespace convoy::control::testing {

inline constexpr unsigned kSeed = 20230512u;  // fixed: every test run draws the same numbers

inline double Uniform(std::mt19937& rng, double low, double high) {
  return std::uniform_real_distribution<double>(low, high)(rng);
}

inline Vec3 UniformVec3(std::mt19937& rng, double low, double high) {
  return Vec3(Uniform(rng, low, high), Uniform(rng, low, high), Uniform(rng, low, high));
}

// psi_L of Section 5.1, an acceleration in world coordinates.
inline Vec3 PaperLeaderDisturbance(double t_s) {
  return Vec3(4.0 + std::cos(0.2 * t_s), 2.0 + 3.0 * std::sin(0.2 * t_s),
              2.0 - 3.0 * std::sin(0.2 * t_s));
}

// psi_F of Section 5.1.
inline Vec3 PaperFollowerDisturbance(double t_s) {
  return Vec3(4.0 + std::sin(0.2 * t_s), 2.0 - 3.0 * std::cos(0.2 * t_s),
              2.0 + 3.0 * std::cos(0.2 * t_s));
}

// Pose and velocity of one robot in the world frame.
struct RobotState {
  Vec3 q = Vec3::Zero();
  Vec3 qd = Vec3::Zero();
};

// Integrates Eq. 2, q'' = M^-1 B(theta) tau + psi(t), over [t_s, t_s + dt_s] with the torque
// held (zero-order hold, as a real actuator sees it), by RK4 with `substeps` substeps.
template <class Disturbance>
RobotState StepPlant(const OmniParams& robot, const RobotState& start, const Vec3& tau_nm,
                     Disturbance&& psi, double t_s, double dt_s, int substeps) {
  RobotState x = start;
  const double h = dt_s / substeps;
  auto derivative = [&](const RobotState& s, double t) {
    RobotState d;
    d.q = s.qd;
    d.qd = Acceleration(robot, s.q[2], tau_nm, psi(t));
    return d;
  };
  auto advance = [](const RobotState& s, const RobotState& d, double step) {
    RobotState r;
    r.q = s.q + step * d.q;
    r.qd = s.qd + step * d.qd;
    return r;
  };
  for (int i = 0; i < substeps; ++i) {
    const double t = t_s + i * h;
    const RobotState k1 = derivative(x, t);
    const RobotState k2 = derivative(advance(x, k1, h / 2), t + h / 2);
    const RobotState k3 = derivative(advance(x, k2, h / 2), t + h / 2);
    const RobotState k4 = derivative(advance(x, k3, h), t + h);
    x.q += h / 6 * (k1.q + 2 * k2.q + 2 * k3.q + k4.q);
    x.qd += h / 6 * (k1.qd + 2 * k2.qd + 2 * k3.qd + k4.qd);
  }
  return x;
}

}  // namespace convoy::control::testing
