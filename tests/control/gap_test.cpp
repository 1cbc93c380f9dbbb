// Lost samples and saturation: the GPIO's predict-only step (PredictGpio / PredictStep) against
// the observer's model in closed form, a gap bridged by prediction against the full-measurement
// run and against treating the gap as one step, and the anti-windup of the controllers (the
// observer sees u = G tau_sat, Eq. 12 / 19).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "convoy/control/angles.hpp"
#include "convoy/control/controller.hpp"
#include "convoy/control/gpio.hpp"
#include "test_support.hpp"

namespace convoy::control {
namespace {

using testing::kSeed;
using testing::Uniform;
using testing::UniformVec3;

constexpr double kDt = 0.01;

TEST(GpioPredict, MatchesTheObserverModelInClosedForm) {
  // Without innovation the observer is e_hat1'' = u + z_hat with z_hat held: after T = g dt,
  // e_hat1 = e1 + e2 T + (u + z) T^2 / 2, e_hat2 = e2 + (u + z) T, z_hat = z (both methods of
  // discretisation hold z_hat and e_hat2 exactly; ZOH also e_hat1).
  std::mt19937 rng(kSeed + 90);
  const DiscreteGpio gpio = LeaderObserver(PaperLeaderPoles(), kDt);
  for (int trial = 0; trial < 50; ++trial) {
    GpioState state;
    state.initialised = true;
    state.e_hat1 = Vec3(Uniform(rng, -1, 1), Uniform(rng, -1, 1), Uniform(rng, -0.5, 0.5));
    state.e_hat2 = UniformVec3(rng, -2, 2);
    state.z_hat = UniformVec3(rng, -5, 5);
    const Vec3 u = UniformVec3(rng, -10, 10);
    const int g = 1 + static_cast<int>(Uniform(rng, 0, 20));
    const GpioState start = state;
    for (int i = 0; i < g; ++i) PredictGpio(gpio, state, u);
    const double t = g * kDt;
    const Vec3 a = u + start.z_hat;
    Vec3 e1 = start.e_hat1 + start.e_hat2 * t + 0.5 * a * t * t;
    e1[2] = WrapAngle(e1[2]);  // the leader's theta axis wraps
    EXPECT_LT((state.e_hat1 - e1).cwiseAbs().maxCoeff(), 1e-12) << "g " << g;
    EXPECT_LT((state.e_hat2 - (start.e_hat2 + a * t)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ(state.z_hat, start.z_hat);
  }
}

TEST(GpioPredict, LeavesAnUninitialisedObserverAlone) {
  const DiscreteGpio gpio = FollowerObserver(PaperFollowerPoles(), kDt);
  GpioState state;
  PredictGpio(gpio, state, Vec3(1, 2, 3));
  EXPECT_FALSE(state.initialised);
  EXPECT_EQ(state.e_hat1, Vec3::Zero());
  EXPECT_EQ(state.e_hat2, Vec3::Zero());
}

// The true error of one observer run, in closed form: e(t) = a sin(w t) per axis, under a
// smooth Psi(t); the known input is what makes it so, u(t) = e''(t) - Psi(t) (Eq. 10-12:
// e'' = u + Psi), given to the observer at each step's start.
struct Truth {
  static Vec3 E(double t) {
    return Vec3(0.2 * std::sin(2.0 * t), 0.1 * std::sin(3.0 * t), 0.05 * std::sin(t));
  }
  static Vec3 Ed(double t) {
    return Vec3(0.4 * std::cos(2.0 * t), 0.3 * std::cos(3.0 * t), 0.05 * std::cos(t));
  }
  static Vec3 Edd(double t) {
    return Vec3(-0.8 * std::sin(2.0 * t), -0.9 * std::sin(3.0 * t), -0.05 * std::sin(t));
  }
  static Vec3 Psi(double t) {
    return Vec3(2.0 + std::cos(0.5 * t), -1.0 + std::sin(0.3 * t), 0.5 * std::sin(t));
  }
  static Vec3 U(double t) { return Edd(t) - Psi(t); }
};

enum class GapMode { kNone, kPredict, kNaive };

// Runs the follower observer for 6 s; samples of ticks [gap_start, gap_start + gap) are lost.
// kPredict propagates across them, kNaive steps once on the next sample as if no time passed.
// Returns |e_hat1 - e| on the first sample after the gap (before its correction) and the
// largest |z_hat - Psi| over the second after the gap.
struct GapErrors {
  double e1_at_resume = 0.0, z_after = 0.0;
};
GapErrors ErrorsAfterGap(GapMode mode, int gap_start, int gap) {
  const DiscreteGpio gpio = FollowerObserver(PaperFollowerPoles(), kDt);
  GpioState state;
  ResetGpio(state, Truth::E(0.0));
  GapErrors errors;
  for (int k = 0; k < 600; ++k) {
    const double t = k * kDt;
    const Vec3 u = Truth::U(t);
    if (k == gap_start + gap) {
      errors.e1_at_resume = (state.e_hat1 - Truth::E(t)).cwiseAbs().maxCoeff();
    }
    const bool lost = mode != GapMode::kNone && k >= gap_start && k < gap_start + gap;
    if (!lost) {
      StepGpio(gpio, state, Truth::E(t), u);
    } else if (mode == GapMode::kPredict) {
      PredictGpio(gpio, state, u);
    }
    if (k >= gap_start + gap && k < gap_start + gap + 100) {
      errors.z_after =
          std::max(errors.z_after, (state.z_hat - Truth::Psi(t + kDt)).cwiseAbs().maxCoeff());
    }
  }
  return errors;
}

TEST(GpioPredict, BridgesAGapCloseToTheFullMeasurementRun) {
  // The follower observer's gains are high (Lambda_0 = 432000): every millimetre of
  // prediction error comes back as a disturbance transient when the next sample corrects it.
  for (const int gap : {1, 3, 10, 30}) {
    const GapErrors full = ErrorsAfterGap(GapMode::kNone, 300, gap);
    const GapErrors predicted = ErrorsAfterGap(GapMode::kPredict, 300, gap);
    const GapErrors naive = ErrorsAfterGap(GapMode::kNaive, 300, gap);
    std::printf(
        "gap %2d ticks: |e_hat1 - e| at resume: full %.2e, predicted %.2e, gap as one step "
        "%.2e; max |z_hat - Psi| over 1 s after: full %.4f, predicted %.4f, one step %.4f\n",
        gap, full.e1_at_resume, predicted.e1_at_resume, naive.e1_at_resume, full.z_after,
        predicted.z_after, naive.z_after);
    // Across a short gap the prediction is as good as the measurements were.
    if (gap <= 3) {
      EXPECT_LT(predicted.z_after, 1.1 * full.z_after) << gap;
    }
    // Taking the gap for one step keeps the old estimate (e moved on by about e' T) and reads
    // the jump as disturbance; predicting roughly halves both errors. What is left is the
    // estimate's own lag at the gap's start (e_hat2 of a ZOH observer of a moving e), carried
    // over T: the full run's |e_hat1 - e| is already 3 mm here.
    if (gap >= 3) {
      EXPECT_GT(naive.e1_at_resume, 1.4 * predicted.e1_at_resume) << gap;
      EXPECT_GT(naive.z_after, 1.4 * predicted.z_after) << gap;
    }
  }
}

TEST(PredictStep, HoldsTheAppliedInputAndCorrectsOnTheNextStep) {
  const OmniParams robot;
  const ControllerParams params = PaperLeaderParams(robot, ControllerKind::kAdrc, kDt);
  ControllerState state;
  const Vec3 q(0.3, 0.2, 0.1), reference(0.0, 0.0, 0.0);
  const ControlOutput first = LeaderStep(params, state, q, reference, kDt);
  ASSERT_EQ(first.status, StepStatus::kOk);
  // u_applied is the saturated torque mapped by M^-1 B(theta) (Eq. 9).
  const Vec3 expected_u = Acceleration(robot, q.z(), first.tau_nm, Vec3::Zero());
  EXPECT_LT((state.u_applied - expected_u).norm(), 1e-12);
  ControllerState predicted = state;
  PredictStep(params, predicted, 4);
  GpioState manual = state.observer;
  for (int i = 0; i < 4; ++i) PredictGpio(params.observer, manual, expected_u);
  EXPECT_EQ(predicted.observer.e_hat1, manual.e_hat1);
  EXPECT_EQ(predicted.observer.e_hat2, manual.e_hat2);
  ControllerState none = state;
  PredictStep(params, none, 0);
  EXPECT_EQ(none.observer.e_hat1, state.observer.e_hat1);
}

TEST(CorrectAppliedTorque, EqualsTheStepTakenWithTheTorqueTheBoardApplied) {
  // A lost answer: the board held an older torque over the interval the last step assumed its
  // own for. The observer is linear in u, so correcting after the fact must equal stepping the
  // observer with the held torque in the first place (Eq. 10-12, u = M^-1 B(theta) tau).
  const OmniParams robot;
  const ControllerParams params = PaperLeaderParams(robot, ControllerKind::kAdrc, kDt);
  std::mt19937 rng(kSeed + 91);
  for (int trial = 0; trial < 20; ++trial) {
    ControllerState state;
    const Vec3 reference = Vec3::Zero();
    const Vec3 q0(Uniform(rng, -0.5, 0.5), Uniform(rng, -0.5, 0.5), Uniform(rng, -0.3, 0.3));
    ASSERT_EQ(LeaderStep(params, state, q0, reference, kDt).status, StepStatus::kOk);
    const ControllerState before = state;
    const Vec3 q1 = q0 + UniformVec3(rng, -0.01, 0.01);
    const ControlOutput step = LeaderStep(params, state, q1, reference, kDt);
    ASSERT_EQ(step.status, StepStatus::kOk);
    const Vec3 held = UniformVec3(rng, -robot.torque_limit_nm, robot.torque_limit_nm);
    CorrectAppliedTorque(params, state, held);

    GpioState manual = before.observer;
    const Vec3 u_held = Acceleration(robot, q1.z(), held, Vec3::Zero());
    StepGpio(params.observer, manual, step.error, u_held);
    EXPECT_LT((state.observer.e_hat1 - manual.e_hat1).norm(), 1e-12) << trial;
    EXPECT_LT((state.observer.e_hat2 - manual.e_hat2).norm(), 1e-12) << trial;
    EXPECT_LT((state.observer.z_hat - manual.z_hat).norm(), 1e-9) << trial;
    EXPECT_LT((state.u_applied - u_held).norm(), 1e-12) << trial;  // what PredictStep holds
    EXPECT_EQ(state.tau_applied_nm, held);
  }
}

TEST(CorrectAppliedTorque, TheTorqueTheStepSentOrNoStepChangesNothing) {
  const OmniParams robot;
  const ControllerParams params = PaperFollowerParams(robot, ControllerKind::kAdrc, kDt);
  ControllerState fresh;
  CorrectAppliedTorque(params, fresh, Vec3(1.0, -1.0, 0.5));  // no step yet
  EXPECT_FALSE(fresh.observer.initialised);
  EXPECT_EQ(fresh.u_applied, Vec3::Zero());
  ControllerState state;
  const Vec3 leader(1.0, 0.0, 0.0), own(0.7, 0.3, 0.05), eta_ref(0.4, 0.785, 0.0);
  const ControlOutput step = FollowerStep(params, state, leader, own, eta_ref, kDt);
  ASSERT_EQ(step.status, StepStatus::kOk);
  const ControllerState stepped = state;
  CorrectAppliedTorque(params, state, step.tau_nm);
  EXPECT_EQ(state.observer.e_hat1, stepped.observer.e_hat1);
  EXPECT_EQ(state.observer.e_hat2, stepped.observer.e_hat2);
  EXPECT_EQ(state.observer.z_hat, stepped.observer.z_hat);
  EXPECT_EQ(state.u_applied, stepped.u_applied);
  // A follower's input map is A_F M^-1 B (Eq. 21): a zero torque (a braked board with the robot
  // at rest) moves the estimate by gamma_u times minus the step's own input.
  CorrectAppliedTorque(params, state, Vec3::Zero());
  EXPECT_EQ(state.u_applied, Vec3::Zero());
  for (int axis = 0; axis < 3; ++axis) {
    const Eigen::Vector3d dx = params.observer.gamma_u[axis] * -stepped.u_applied[axis];
    EXPECT_NEAR(state.observer.e_hat2[axis], stepped.observer.e_hat2[axis] + dx[1], 1e-12);
    EXPECT_NEAR(state.observer.z_hat[axis], stepped.observer.z_hat[axis] + dx[2], 1e-9);
  }
}

TEST(AntiWindup, TheObserverSeesTheSaturatedTorque) {
  // A large error demands far more than the limit: the observer must be stepped with the
  // torque applied, G tau_sat, and not with the demand.
  const OmniParams robot;
  const ControllerParams params = PaperLeaderParams(robot, ControllerKind::kAdrc, kDt);
  ControllerState state;
  const Vec3 q(3.0, -2.0, 0.4), reference(0.0, 0.0, 0.0);
  const GpioState before = [&] {
    GpioState s;
    ResetGpio(s, Vec3(3.0, -2.0, 0.4));
    return s;
  }();
  const ControlOutput out = LeaderStep(params, state, q, reference, kDt);
  ASSERT_EQ(out.status, StepStatus::kOk);
  ASSERT_TRUE(out.saturated);
  EXPECT_LE(out.tau_nm.cwiseAbs().maxCoeff(), robot.torque_limit_nm);
  GpioState manual = before;
  StepGpio(params.observer, manual, q - reference,
           Acceleration(robot, q.z(), out.tau_nm, Vec3::Zero()));
  EXPECT_LT((state.observer.z_hat - manual.z_hat).norm(), 1e-12);
  EXPECT_LT((state.observer.e_hat2 - manual.e_hat2).norm(), 1e-12);
}

TEST(AntiWindup, NoDisturbanceIsInventedWhileTheWheelsSaturate) {
  // A leader starting 20 m from a fixed reference, no disturbance: the wheels saturate for a
  // long stretch (the ADRC demands K_p e = 225 * 20 m/s^2, the wheels give about 25). The true
  // Psi is zero, so |z_hat| must stay a fraction of what the wheels can do; an observer fed
  // the demanded torque would read the unmet demand (thousands of m/s^2) as Psi.
  const OmniParams robot;
  const ControllerParams params = PaperLeaderParams(robot, ControllerKind::kAdrc, kDt);
  ControllerState state;
  testing::RobotState plant;
  plant.q = Vec3(16.0, -12.0, 0.3);
  const Vec3 reference = Vec3::Zero();
  const double max_accel =
      Acceleration(robot, 0.0, Vec3(robot.torque_limit_nm, -robot.torque_limit_nm, 0.0),
                   Vec3::Zero())
          .head<2>()
          .norm();
  int saturated = 0;
  double worst_z = 0.0, worst_wound_up_z = 0.0;
  // The contrast: the same observer fed the demanded acceleration v of Eq. 14
  // (v = -K_p e - K_d e_hat2 - z_hat, what G tau would be without the limit).
  GpioState wound_up;
  for (int k = 0; k < 800; ++k) {
    const ControlOutput out = LeaderStep(params, state, plant.q, reference, kDt);
    ASSERT_EQ(out.status, StepStatus::kOk);
    saturated += out.saturated ? 1 : 0;
    worst_z = std::max(worst_z, out.z_hat.head<2>().norm());
    if (!wound_up.initialised) ResetGpio(wound_up, out.error);
    const Vec3 demand = -params.adrc.kp.cwiseProduct(out.error) -
                        params.adrc.kd.cwiseProduct(out.e_hat2) - out.z_hat;
    StepGpio(params.observer, wound_up, out.error, demand);
    worst_wound_up_z = std::max(worst_wound_up_z, wound_up.z_hat.head<2>().norm());
    plant = testing::StepPlant(
        robot, plant, out.tau_nm, [](double) { return Vec3::Zero(); }, k * kDt, kDt, 10);
  }
  std::printf(
      "saturated %d of 800 ticks, max |z_hat_xy| %.4f m/s^2 (wheels: %.2f m/s^2; an observer "
      "fed the demand: %.1f m/s^2)\n",
      saturated, worst_z, max_accel, worst_wound_up_z);
  EXPECT_GT(saturated, 100);  // the premise: a long saturated stretch
  EXPECT_LT(worst_z, max_accel);
  EXPECT_GT(worst_wound_up_z, 20.0 * worst_z);
  EXPECT_LT(plant.q.head<2>().norm(), 0.05);  // and it gets there
}

}  // namespace
}  // namespace convoy::control
