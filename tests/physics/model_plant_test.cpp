// ModelPlant: RK4 integration of Eq. 2 against closed forms, its convergence order, and the
// energy balance of the wheels' work.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "convoy/physics/plant.hpp"
#include "test_support.hpp"

namespace convoy::physics {
namespace {

using testing::At;
using testing::KineticEnergy;
using testing::OmniParams;
using testing::Vec3;

// Closed form of Eq. 2 for torques with tau1 + tau2 + tau3 = 0 (no torque about z, so theta
// turns at its constant initial rate w) plus a constant planar psi. With the wheel angles phi_i
// of omni_model.hpp, (B tau)_x = sum -tau_i sin(theta + phi_i) / r and (B tau)_y = sum tau_i
// cos(theta + phi_i) / r, integrated twice in t with theta = theta0 + w t.
RobotState ClosedForm(const OmniParams& p, const RobotState& s0, const Vec3& tau, const Vec3& psi,
                      double t) {
  const double m = control::MassDiagonal(p)[0];
  const double w = s0.q_dot[2];
  const double th0 = s0.q[2];
  const double th = th0 + w * t;
  const double phi[3] = {p.wheel_offset_rad, control::kPi - p.wheel_offset_rad, 1.5 * control::kPi};
  RobotState s;
  s.q = s0.q + s0.q_dot * t + 0.5 * psi * t * t;
  s.q[2] = th;
  s.q_dot = s0.q_dot + psi * t;
  s.q_dot[2] = w;
  for (int i = 0; i < 3; ++i) {
    const double k = tau[i] / (p.wheel_radius_m * m);
    const double a0 = th0 + phi[i], a = th + phi[i];
    s.q_dot[0] += k * (std::cos(a) - std::cos(a0)) / w;
    s.q_dot[1] += k * (std::sin(a) - std::sin(a0)) / w;
    s.q[0] += k * ((std::sin(a) - std::sin(a0)) / w - t * std::cos(a0)) / w;
    s.q[1] += k * ((std::cos(a0) - std::cos(a)) / w - t * std::sin(a0)) / w;
  }
  return s;
}

double PositionError(const RobotState& a, const RobotState& b) {
  return (a.q - b.q).norm() + (a.q_dot - b.q_dot).norm();
}

TEST(ModelPlant, ZeroTorqueConstantPsiIsExactParabola) {
  const OmniParams p;
  RobotState s0 = At(0.3, -0.2, 0.5);
  s0.q_dot = Vec3(0.1, -0.4, 0.7);
  const Vec3 psi(0.8, -1.2, 2.5);
  ModelPlant plant({p}, {s0}, 3);
  const std::vector<Vec3> tau(1, Vec3::Zero()), disturbance(1, psi);
  const double dt = 0.01;
  for (int k = 0; k < 200; ++k) plant.Step(tau, disturbance, dt);
  const double t = 200 * dt;
  // RK4 integrates a quadratic exactly: only rounding remains.
  const Vec3 q = s0.q + s0.q_dot * t + 0.5 * psi * t * t;
  EXPECT_LT((plant.state(0).q - q).norm(), 1e-12);
  EXPECT_LT((plant.state(0).q_dot - (s0.q_dot + psi * t)).norm(), 1e-12);
  EXPECT_NEAR(plant.time_s(), t, 1e-12);
}

TEST(ModelPlant, MatchesClosedFormOfTurningRobot) {
  const OmniParams p;
  RobotState s0 = At(0.0, 0.0, 0.3);
  s0.q_dot = Vec3(0.2, 0.1, 4.0);
  const Vec3 tau(0.05, 0.03, -0.08);  // sums to zero: theta'' = 0
  const Vec3 psi(0.3, -0.2, 0.0);
  ModelPlant plant({p}, {s0}, 10);
  const std::vector<Vec3> taus(1, tau), psis(1, psi);
  for (int k = 0; k < 300; ++k) plant.Step(taus, psis, 0.01);
  const RobotState exact = ClosedForm(p, s0, tau, psi, 3.0);
  EXPECT_LT(PositionError(plant.state(0), exact), 1e-9);
  // The closed form itself is a check of the model: it moved.
  EXPECT_GT((exact.q - s0.q).norm(), 0.5);
}

TEST(ModelPlant, Rk4ConvergesWithFourthOrder) {
  const OmniParams p;
  RobotState s0 = At(0.0, 0.0, 0.3);
  s0.q_dot = Vec3(0.2, 0.1, 6.0);
  const Vec3 tau(0.2, 0.1, -0.3);
  const Vec3 psi(0.3, -0.2, 0.0);
  const double dt = 0.04, duration = 2.0;
  const RobotState exact = ClosedForm(p, s0, tau, psi, duration);
  std::vector<double> errors;
  for (int substeps : {1, 2, 4, 8}) {
    ModelPlant plant({p}, {s0}, substeps);
    const std::vector<Vec3> taus(1, tau), psis(1, psi);
    for (int k = 0; k < static_cast<int>(std::lround(duration / dt)); ++k) {
      plant.Step(taus, psis, dt);
    }
    errors.push_back(PositionError(plant.state(0), exact));
  }
  for (std::size_t i = 0; i + 1 < errors.size(); ++i) {
    const double ratio = errors[i] / errors[i + 1];
    std::printf("RK4 error h=%.4f s: %.3e, halved: %.3e, ratio %.2f\n", dt / (1 << i), errors[i],
                errors[i + 1], ratio);
    EXPECT_GT(ratio, 13.0);
    EXPECT_LT(ratio, 19.0);
  }
}

TEST(ModelPlant, KineticEnergyChangeEqualsWheelWork) {
  const OmniParams p;
  RobotState s0 = At(0.0, 0.0, 0.0);
  s0.q_dot = Vec3(0.1, 0.0, 0.5);
  ModelPlant plant({p}, {s0}, 4);
  const std::vector<Vec3> psi(1, Vec3::Zero());
  std::vector<Vec3> tau(1);
  // Wheel power tau . omega with omega = J(theta) q' (= (B tau) . q', Eq. 2), integrated by
  // Simpson's rule over each held-torque interval (two half steps of the same torque).
  const auto power = [&](const Vec3& t) {
    const RobotState& s = plant.state(0);
    return t.dot(control::WheelJacobian(p, s.q[2]) * s.q_dot);
  };
  const double dt = 0.01;
  double work = 0.0, work_scale = 0.0;
  for (int k = 0; k < 500; ++k) {
    const double t = k * dt;
    tau[0] = Vec3(0.2 * std::sin(1.3 * t), 0.15 * std::cos(0.7 * t), -0.1 * std::sin(2.1 * t + 1));
    const double p0 = power(tau[0]);
    plant.Step(tau, psi, 0.5 * dt);
    const double p1 = power(tau[0]);
    plant.Step(tau, psi, 0.5 * dt);
    const double p2 = power(tau[0]);
    work += dt / 6.0 * (p0 + 4.0 * p1 + p2);
    work_scale += dt / 6.0 * (std::abs(p0) + 4.0 * std::abs(p1) + std::abs(p2));
  }
  const double delta_energy = KineticEnergy(p, plant.state(0)) - KineticEnergy(p, s0);
  std::printf("kinetic energy change %.9f J, wheel work %.9f J (|P| integral %.6f J)\n",
              delta_energy, work, work_scale);
  EXPECT_GT(work_scale, 0.1);
  EXPECT_NEAR(delta_energy, work, 1e-7 * work_scale);
}

TEST(ModelPlant, InactiveRobotAtRestGetsNoTorque) {
  const OmniParams p;
  ModelPlant plant({p, p}, {At(0, 0), At(5, 0)}, 4);
  plant.SetActive(1, false);
  EXPECT_TRUE(plant.active(0));
  EXPECT_FALSE(plant.active(1));
  const std::vector<Vec3> tau(2, Vec3(0.3, -0.2, 0.1)), psi(2, Vec3::Zero());
  for (int k = 0; k < 50; ++k) plant.Step(tau, psi, 0.01);
  EXPECT_GT(plant.state(0).q_dot.norm(), 0.1);
  EXPECT_EQ(plant.state(1).q, Vec3(5, 0, 0));
  EXPECT_EQ(plant.state(1).q_dot, Vec3::Zero());
  plant.SetActive(1, true);
  plant.Step(tau, psi, 0.01);
  EXPECT_GT(plant.state(1).q_dot.norm(), 0.0);
}

// Out of the convoy (ROLE_OUT) means "brake to standstill and hold": an inactive robot moving
// at 0.5 m/s under a constant disturbance psi comes to rest and then creeps at about
// |psi| dt, while a robot given zero torque (what an inactive one used to get) coasts and drifts.
TEST(ModelPlant, InactiveRobotBrakesToStandstillAndHoldsUnderPsi) {
  testing::ExpectInactiveRobotBrakesToStandstillAndHolds(
      [](std::vector<OmniParams> params, std::vector<RobotState> states) {
        return ModelPlant(params, states, 4);
      });
}

TEST(ModelPlant, NonFiniteInputsAreZeroedAndCounted) {
  const OmniParams p;
  ModelPlant plant({p}, {At(0, 0)}, 2);
  const std::vector<Vec3> tau(1, Vec3(NAN, 0.0, INFINITY)), psi(1, Vec3(0.0, NAN, 0.0));
  plant.Step(tau, psi, 0.01);
  EXPECT_EQ(plant.nonfinite_input_count(), 3u);
  EXPECT_EQ(plant.state(0).q, Vec3::Zero());
  EXPECT_TRUE(plant.state(0).q_dot.allFinite());
}

TEST(ModelPlant, RejectsBadConstruction) {
  const OmniParams p;
  EXPECT_THROW(ModelPlant({p}, {}, 4), std::invalid_argument);
  EXPECT_THROW(ModelPlant({p}, {At(0, 0)}, 0), std::invalid_argument);
  // The same substeps limit as BulletConfig's: a scenario's plant_substeps serves both plants.
  EXPECT_NO_THROW(ModelPlant({p}, {At(0, 0)}, kMaxSubsteps));
  EXPECT_THROW(ModelPlant({p}, {At(0, 0)}, kMaxSubsteps + 1), std::invalid_argument);
  OmniParams bad;
  bad.mass_kg = -1.0;
  EXPECT_THROW(ModelPlant({bad}, {At(0, 0)}, 4), std::invalid_argument);
  try {
    ModelPlant({p}, {At(NAN, 0)}, 4);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("expected"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace convoy::physics
