// Angle wrapping: WrapAngle's range, the short-way-round errors of the leader and the follower
// (Eq. 9, Eq. 16), and an observer and a closed loop that do not kick when an angle crosses +-pi.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "convoy/control/angles.hpp"
#include "convoy/control/controller.hpp"
#include "convoy/control/formation.hpp"
#include "convoy/control/trajectory.hpp"
#include "test_support.hpp"

namespace convoy::control {
namespace {

using testing::kSeed;
using testing::Uniform;

TEST(WrapAngle, RangeIsMinusPiExcludedToPiIncluded) {
  EXPECT_EQ(WrapAngle(kPi), kPi);
  EXPECT_EQ(WrapAngle(-kPi), kPi);
  EXPECT_EQ(WrapAngle(3 * kPi), kPi);
  EXPECT_EQ(WrapAngle(-3 * kPi), kPi);
  EXPECT_EQ(WrapAngle(0.0), 0.0);
  std::mt19937 rng(kSeed + 40);
  for (int trial = 0; trial < 10000; ++trial) {
    const double angle = Uniform(rng, -100.0, 100.0);
    const double wrapped = WrapAngle(angle);
    ASSERT_GT(wrapped, -kPi) << angle;
    ASSERT_LE(wrapped, kPi) << angle;
    // Same direction: differs by a whole number of turns.
    const double turns = (angle - wrapped) / (2 * kPi);
    ASSERT_NEAR(turns, std::round(turns), 1e-9) << angle;
    // Idempotent.
    ASSERT_EQ(WrapAngle(wrapped), wrapped) << angle;
  }
}

TEST(WrapAngle, ValuesAcrossPiAndMultiplesOfTwoPi) {
  for (int turns = -5; turns <= 5; ++turns) {
    const double base = 2 * kPi * turns;
    EXPECT_NEAR(WrapAngle(base), 0.0, 1e-12) << turns;
    EXPECT_NEAR(WrapAngle(base + 0.1), 0.1, 1e-12) << turns;
    EXPECT_NEAR(WrapAngle(base - 0.1), -0.1, 1e-12) << turns;
    EXPECT_NEAR(WrapAngle(base + kPi - 0.01), kPi - 0.01, 1e-12) << turns;
    EXPECT_NEAR(WrapAngle(base + kPi + 0.01), -kPi + 0.01, 1e-12) << turns;
  }
}

TEST(AngleErrors, LeaderHeadingErrorTakesTheShortWayRound) {
  const ControllerParams params = PaperLeaderParams(OmniParams{}, ControllerKind::kAdrc, 0.01);
  ControllerState state;
  const ControlOutput out =
      LeaderStep(params, state, Vec3(0, 0, kPi - 0.01), Vec3(0, 0, -kPi + 0.01), 0.01);
  ASSERT_EQ(out.status, StepStatus::kOk);
  EXPECT_NEAR(out.error[2], -0.02, 1e-12);
  // Only K_p e matters on the first step (e_hat2 = z_hat = 0): a small torque, far from the limit.
  EXPECT_LT(out.tau_nm.cwiseAbs().maxCoeff(), 0.05);
  EXPECT_FALSE(out.saturated);
}

TEST(AngleErrors, FollowerAngleErrorsTakeTheShortWayRound) {
  const ControllerParams params = PaperFollowerParams(OmniParams{}, ControllerKind::kAdrc, 0.01);
  // Follower at the origin heading pi - 0.01, leader straight ahead at 0.4 m: alpha = 0.
  const double heading = kPi - 0.01;
  const Vec3 follower(0, 0, heading);
  const Vec3 leader(0.4 * std::cos(heading), 0.4 * std::sin(heading), 0);
  ControllerState follower_state;
  const ControlOutput f = FollowerStep(params, follower_state, leader, follower,
                                       Vec3(0.4, -2 * kPi + 0.01, -kPi + 0.01), 0.01);
  ASSERT_EQ(f.status, StepStatus::kOk);
  EXPECT_NEAR(f.error[0], 0.0, 1e-12);
  EXPECT_NEAR(f.error[1], -0.01, 1e-9);  // alpha = 0 vs alpha* = 0.01 (mod 2 pi)
  EXPECT_NEAR(f.error[2], -0.02, 1e-12);
}

TEST(AngleErrors, ObserverSeesAnAngleCrossingPiTheShortWay) {
  // The same smooth error signal, once wrapped to (-pi, pi] and once not, crossing pi several
  // times: the observer on an angular axis must give the same e_hat2 and z_hat and the same
  // e_hat1 modulo 2 pi.
  const DiscreteGpio wrapped_gpio = LeaderObserver(GpioPoles{}, 0.01);  // theta axis angular
  DiscreteGpio plain_gpio = wrapped_gpio;
  plain_gpio.angular_axis = {false, false, false};
  GpioState wrapped, plain;
  auto signal = [](double t) { return kPi - 0.3 + 0.5 * std::sin(1.3 * t); };
  ResetGpio(wrapped, Vec3(0, 0, WrapAngle(signal(0))));
  ResetGpio(plain, Vec3(0, 0, signal(0)));
  int crossings = 0;
  for (int k = 0; k < 1000; ++k) {
    const double t = 0.01 * k;
    if (k > 0 && (WrapAngle(signal(t)) < 0) != (WrapAngle(signal(t - 0.01)) < 0)) ++crossings;
    const Vec3 u(0, 0, std::cos(t));
    StepGpio(wrapped_gpio, wrapped, Vec3(0, 0, WrapAngle(signal(t))), u);
    StepGpio(plain_gpio, plain, Vec3(0, 0, signal(t)), u);
    ASSERT_NEAR(wrapped.e_hat2[2], plain.e_hat2[2], 1e-6 * (1 + std::abs(plain.e_hat2[2])))
        << "t=" << t;
    ASSERT_NEAR(wrapped.z_hat[2], plain.z_hat[2], 1e-6 * (1 + std::abs(plain.z_hat[2])))
        << "t=" << t;
    ASSERT_NEAR(WrapAngle(wrapped.e_hat1[2] - plain.e_hat1[2]), 0.0, 1e-9) << "t=" << t;
    ASSERT_GT(wrapped.e_hat1[2], -kPi);
    ASSERT_LE(wrapped.e_hat1[2], kPi);
  }
  EXPECT_GE(crossings, 4);  // the wrapped signal really jumped across +-pi
}

TEST(AngleErrors, LeaderTurningThroughPiDoesNotKick) {
  // A leader holding (0, 0) while its heading reference turns at 0.2 rad/s through +-pi.
  // Reference and measurement are both wrapped to (-pi, pi], as a motion-capture system and a
  // scenario would give them; they cross +-pi at slightly different steps. Closed loop on
  // Eq. 2 with the paper's gains and no disturbance, started on the reference.
  const OmniParams robot;
  const double dt = 0.01;
  for (ControllerKind kind : {ControllerKind::kAdrc, ControllerKind::kSlidingMode}) {
    const ControllerParams params = PaperLeaderParams(robot, kind, dt);
    const Line reference{Vec3(0, 0, kPi - 1.0), Vec3(0, 0, 0.2)};  // crosses pi at t = 5 s
    ControllerState state;
    testing::RobotState plant;
    plant.q = reference.start;
    plant.qd = reference.velocity;
    auto no_disturbance = [](double) { return Vec3::Zero(); };
    double max_tau_before = 0, max_tau_crossing = 0, max_error = 0;
    double max_z_jump_before = 0, max_z_jump_crossing = 0;
    Vec3 previous_z = Vec3::Zero();
    for (int k = 0; k < 1000; ++k) {
      const double t = k * dt;
      Vec3 measured = plant.q, wanted = Evaluate(reference, t).q;
      measured[2] = WrapAngle(measured[2]);
      wanted[2] = WrapAngle(wanted[2]);
      const ControlOutput out = LeaderStep(params, state, measured, wanted, dt);
      ASSERT_EQ(out.status, StepStatus::kOk);
      const double tau = out.tau_nm.cwiseAbs().maxCoeff();
      const double z_jump = (out.z_hat - previous_z).cwiseAbs().maxCoeff();
      if (t > 1.0 && t < 4.0) {
        max_tau_before = std::max(max_tau_before, tau);
        max_z_jump_before = std::max(max_z_jump_before, z_jump);
      }
      if (t >= 4.0) {  // both crossings of +-pi happen around t = 5 s
        max_tau_crossing = std::max(max_tau_crossing, tau);
        max_z_jump_crossing = std::max(max_z_jump_crossing, z_jump);
        max_error = std::max(max_error, out.error.cwiseAbs().maxCoeff());
      }
      previous_z = out.z_hat;
      plant = testing::StepPlant(robot, plant, out.tau_nm, no_disturbance, t, dt, 10);
    }
    std::printf(
        "[ measured ] %s heading through pi: max |tau| before %.2e, across %.2e N m; "
        "max |dz_hat| per step before %.2e, across %.2e; max |e| %.2e\n",
        ToString(kind), max_tau_before, max_tau_crossing, max_z_jump_before, max_z_jump_crossing,
        max_error);
    // A 2 pi heading error would demand K_p 2 pi = 628 rad/s^2 and saturate every wheel
    // (1.4 N m). Sliding mode chatters at about 0.26 N m with or without a crossing; ADRC
    // needs ~1e-14 N m here.
    EXPECT_LT(max_tau_crossing, 0.5) << ToString(kind);
    EXPECT_LT(max_tau_crossing, 1.5 * max_tau_before + 1e-3) << ToString(kind);
    EXPECT_LT(max_z_jump_crossing, 1.5 * max_z_jump_before + 1e-3) << ToString(kind);
    EXPECT_LT(max_error, 0.01) << ToString(kind);
    if (kind == ControllerKind::kAdrc) {
      EXPECT_LT(max_tau_crossing, 1e-6);
    }
    EXPECT_LT(std::abs(WrapAngle(plant.q[2] - Evaluate(reference, 10.0).q[2])), 0.01);
  }
}

}  // namespace
}  // namespace convoy::control
