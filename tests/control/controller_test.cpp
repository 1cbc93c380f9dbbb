// Controller steps (Eq. 14, Eq. 21, Section 5.1 super-twisting): saturation under huge errors,
// and the hot-loop error tier: invalid measurements, degenerate geometry and a step-size
// mismatch give a status, zero torques and an unchanged state.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "convoy/control/controller.hpp"
#include "convoy/control/formation.hpp"
#include "test_support.hpp"

namespace convoy::control {
namespace {

using testing::kSeed;
using testing::UniformVec3;

constexpr double kDt = 0.01;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const ControllerKind kKinds[] = {ControllerKind::kAdrc, ControllerKind::kSlidingMode};

void ExpectSameState(const ControllerState& before, const ControllerState& after,
                     const std::string& context) {
  EXPECT_EQ(before.observer.initialised, after.observer.initialised) << context;
  EXPECT_EQ(before.observer.e_hat1, after.observer.e_hat1) << context;
  EXPECT_EQ(before.observer.e_hat2, after.observer.e_hat2) << context;
  EXPECT_EQ(before.observer.z_hat, after.observer.z_hat) << context;
  EXPECT_EQ(before.sm_nu, after.sm_nu) << context;
}

void ExpectRejected(const ControlOutput& out, StepStatus status, const std::string& context) {
  EXPECT_EQ(out.status, status) << context << ": got " << ToString(out.status);
  EXPECT_EQ(out.tau_nm, Vec3::Zero()) << context;
  EXPECT_FALSE(out.saturated) << context;
}

// A state that has run for a while (so that "unchanged" is not trivially zero == zero).
ControllerState WarmLeaderState(const ControllerParams& params) {
  ControllerState state;
  for (int k = 0; k < 50; ++k) {
    LeaderStep(params, state, Vec3(0.1, -0.05, 0.2), Vec3::Zero(), kDt);
  }
  return state;
}

ControllerState WarmFollowerState(const ControllerParams& params) {
  ControllerState state;
  for (int k = 0; k < 50; ++k) {
    FollowerStep(params, state, Vec3(0.5, 0.1, 0.0), Vec3(0.0, 0.0, 0.1), Vec3(0.4, kPi / 4, 0.0),
                 kDt);
  }
  return state;
}

TEST(Controller, StatusNames) {
  EXPECT_STREQ(ToString(StepStatus::kOk), "ok");
  EXPECT_STREQ(ToString(StepStatus::kInvalidMeasurement), "invalid_measurement");
  EXPECT_STREQ(ToString(StepStatus::kDegenerateGeometry), "degenerate_geometry");
  EXPECT_STREQ(ToString(StepStatus::kStepMismatch), "step_mismatch");
  EXPECT_STREQ(ToString(ControllerKind::kAdrc), "adrc");
  EXPECT_STREQ(ToString(ControllerKind::kSlidingMode), "sliding_mode");
}

TEST(Controller, HugeErrorsSaturateEveryWheel) {
  const OmniParams robot;
  std::mt19937 rng(kSeed + 50);
  for (ControllerKind kind : kKinds) {
    const ControllerParams leader = PaperLeaderParams(robot, kind, kDt);
    const ControllerParams follower = PaperFollowerParams(robot, kind, kDt);
    ControllerState leader_state, follower_state;
    for (int k = 0; k < 200; ++k) {
      // Errors of tens of metres and radians, changing every step.
      const Vec3 far = UniformVec3(rng, -50.0, 50.0);
      const ControlOutput l = LeaderStep(leader, leader_state, far, Vec3::Zero(), kDt);
      ASSERT_EQ(l.status, StepStatus::kOk);
      ASSERT_TRUE(l.saturated) << ToString(kind) << " k=" << k;
      ASSERT_LE(l.tau_nm.cwiseAbs().maxCoeff(), robot.torque_limit_nm);
      ASSERT_TRUE(l.tau_nm.allFinite());
      const ControlOutput f =
          FollowerStep(follower, follower_state, far, Vec3::Zero(), Vec3(0.4, kPi / 4, 0.0), kDt);
      ASSERT_EQ(f.status, StepStatus::kOk);
      ASSERT_TRUE(f.saturated) << ToString(kind) << " k=" << k;
      ASSERT_LE(f.tau_nm.cwiseAbs().maxCoeff(), robot.torque_limit_nm);
      ASSERT_TRUE(f.tau_nm.allFinite());
    }
  }
  // A lower limit is honoured too.
  OmniParams weak;
  weak.torque_limit_nm = 0.2;
  const ControllerParams params = PaperLeaderParams(weak, ControllerKind::kAdrc, kDt);
  ControllerState state;
  const ControlOutput out = LeaderStep(params, state, Vec3(5, 5, 1), Vec3::Zero(), kDt);
  EXPECT_TRUE(out.saturated);
  EXPECT_LE(out.tau_nm.cwiseAbs().maxCoeff(), 0.2);
  EXPECT_GE(out.tau_nm.cwiseAbs().maxCoeff(), 0.2);  // and used up to it
}

TEST(Controller, SmallErrorsDoNotSaturate) {
  const ControllerParams params = PaperLeaderParams(OmniParams{}, ControllerKind::kAdrc, kDt);
  ControllerState state;
  const ControlOutput out = LeaderStep(params, state, Vec3(1e-3, -1e-3, 1e-3), Vec3::Zero(), kDt);
  EXPECT_EQ(out.status, StepStatus::kOk);
  EXPECT_FALSE(out.saturated);
  EXPECT_GT(out.tau_nm.norm(), 0.0);
}

TEST(Controller, InvalidMeasurementGivesZeroTorquesAndKeepsTheState) {
  const OmniParams robot;
  for (ControllerKind kind : kKinds) {
    const ControllerParams leader = PaperLeaderParams(robot, kind, kDt);
    const ControllerParams follower = PaperFollowerParams(robot, kind, kDt);
    for (double bad : {kNan, kInf, -kInf}) {
      for (int component = 0; component < 3; ++component) {
        const std::string context = std::string(ToString(kind)) + " bad=" + std::to_string(bad) +
                                    " component " + std::to_string(component);
        Vec3 bad_pose(0.1, 0.2, 0.3);
        bad_pose[component] = bad;

        ControllerState state = WarmLeaderState(leader);
        const ControllerState before = state;
        ExpectRejected(LeaderStep(leader, state, bad_pose, Vec3::Zero(), kDt),
                       StepStatus::kInvalidMeasurement, "leader measured " + context);
        ExpectRejected(LeaderStep(leader, state, Vec3::Zero(), bad_pose, kDt),
                       StepStatus::kInvalidMeasurement, "leader reference " + context);
        ExpectSameState(before, state, "leader " + context);

        ControllerState fresh;  // a first step that is rejected does not initialise
        ExpectRejected(LeaderStep(leader, fresh, bad_pose, Vec3::Zero(), kDt),
                       StepStatus::kInvalidMeasurement, "fresh leader " + context);
        EXPECT_FALSE(fresh.observer.initialised) << context;

        ControllerState f_state = WarmFollowerState(follower);
        const ControllerState f_before = f_state;
        const Vec3 eta_ref(0.4, kPi / 4, 0.0);
        ExpectRejected(FollowerStep(follower, f_state, bad_pose, Vec3::Zero(), eta_ref, kDt),
                       StepStatus::kInvalidMeasurement, "follower leader pose " + context);
        ExpectRejected(FollowerStep(follower, f_state, Vec3(1, 0, 0), bad_pose, eta_ref, kDt),
                       StepStatus::kInvalidMeasurement, "follower own pose " + context);
        Vec3 bad_eta_ref = eta_ref;
        bad_eta_ref[component] = bad;
        ExpectRejected(
            FollowerStep(follower, f_state, Vec3(1, 0, 0), Vec3::Zero(), bad_eta_ref, kDt),
            StepStatus::kInvalidMeasurement, "follower reference " + context);
        ExpectSameState(f_before, f_state, "follower " + context);
      }
    }
  }
}

TEST(Controller, OverflowingErrorIsRejectedWithoutTouchingTheState) {
  // Finite inputs whose error, control effort or observer update overflows to inf: the step
  // must be rejected (kInvalidMeasurement) with zero torques, the state left as it was, and
  // the next sane steps must work (an observer that had swallowed inf would stay NaN for ever).
  const OmniParams robot;
  const double huge = std::numeric_limits<double>::max();
  for (ControllerKind kind : kKinds) {
    const ControllerParams leader = PaperLeaderParams(robot, kind, kDt);
    for (bool warm : {false, true}) {
      const std::string context = std::string(ToString(kind)) + (warm ? " warm" : " fresh");
      ControllerState state = warm ? WarmLeaderState(leader) : ControllerState{};
      const ControllerState before = state;
      // e overflows; then e finite but K_p e (ADRC) or the observer update (both) overflows.
      for (const Vec3& measured : {Vec3(huge, 0, 0), Vec3(0, 0.5 * huge, 0)}) {
        const Vec3 reference = measured[0] == huge ? Vec3(-huge, 0, 0) : Vec3::Zero();
        const ControlOutput out = LeaderStep(leader, state, measured, reference, kDt);
        EXPECT_EQ(out.status, StepStatus::kInvalidMeasurement) << context;
        EXPECT_EQ(out.tau_nm, Vec3::Zero()) << context;
        ExpectSameState(before, state, context);
      }
      const ControllerParams follower = PaperFollowerParams(robot, kind, kDt);
      ControllerState f_state;
      const ControlOutput f = FollowerStep(follower, f_state, Vec3(huge, huge, 0),
                                           Vec3(-huge, 0, 0), Vec3(0.4, kPi / 4, 0), kDt);
      EXPECT_EQ(f.status, StepStatus::kInvalidMeasurement) << context;
      EXPECT_EQ(f.tau_nm, Vec3::Zero()) << context;
      ExpectSameState(ControllerState{}, f_state, context);
      for (int k = 0; k < 3; ++k) {
        const ControlOutput next = LeaderStep(leader, state, Vec3(0.01, 0, 0), Vec3::Zero(), kDt);
        EXPECT_EQ(next.status, StepStatus::kOk) << context << " k=" << k;
        EXPECT_TRUE(next.tau_nm.allFinite() && next.z_hat.allFinite()) << context << " k=" << k;
      }
    }
  }
}

TEST(Controller, FollowerTooCloseIsDegenerateWithZeroTorques) {
  const OmniParams robot;
  for (ControllerKind kind : kKinds) {
    const ControllerParams follower = PaperFollowerParams(robot, kind, kDt);
    const Vec3 eta_ref(0.4, kPi / 4, 0.0);
    for (double distance :
         {0.0, 1e-9, 0.5 * follower.min_distance_m, 0.999 * follower.min_distance_m}) {
      const std::string context = std::string(ToString(kind)) + " d=" + std::to_string(distance);
      ControllerState state = WarmFollowerState(follower);
      const ControllerState before = state;
      const Vec3 own(0.3, -0.2, 0.5);
      const Vec3 leader = own + Vec3(distance * std::cos(0.7), distance * std::sin(0.7), 0.0);
      const ControlOutput out = FollowerStep(follower, state, leader, own, eta_ref, kDt);
      ExpectRejected(out, StepStatus::kDegenerateGeometry, context);
      EXPECT_TRUE(out.tau_nm.allFinite()) << context;
      EXPECT_TRUE(out.error.allFinite() && out.e_hat2.allFinite() && out.z_hat.allFinite())
          << context;
      ExpectSameState(before, state, context);
    }
    // Just above the threshold the step runs.
    ControllerState state;
    const ControlOutput out = FollowerStep(
        follower, state, Vec3(2.0 * follower.min_distance_m, 0, 0), Vec3::Zero(), eta_ref, kDt);
    EXPECT_EQ(out.status, StepStatus::kOk);
    EXPECT_TRUE(out.tau_nm.allFinite());
  }
}

TEST(Controller, StepSizeMismatchIsRejected) {
  const OmniParams robot;
  for (ControllerKind kind : kKinds) {
    const ControllerParams leader = PaperLeaderParams(robot, kind, kDt);
    const ControllerParams follower = PaperFollowerParams(robot, kind, kDt);
    for (double dt : {0.005, 0.0101, 0.02, 0.0, -0.01, kNan}) {
      const std::string context = std::string(ToString(kind)) + " dt=" + std::to_string(dt);
      ControllerState state = WarmLeaderState(leader);
      const ControllerState before = state;
      ExpectRejected(LeaderStep(leader, state, Vec3(0.1, 0, 0), Vec3::Zero(), dt),
                     StepStatus::kStepMismatch, "leader " + context);
      ExpectSameState(before, state, "leader " + context);
      ControllerState f_state = WarmFollowerState(follower);
      const ControllerState f_before = f_state;
      ExpectRejected(
          FollowerStep(follower, f_state, Vec3(1, 0, 0), Vec3::Zero(), Vec3(0.4, kPi / 4, 0), dt),
          StepStatus::kStepMismatch, "follower " + context);
      ExpectSameState(f_before, f_state, "follower " + context);
    }
    // Rounding-level differences are accepted.
    ControllerState state;
    EXPECT_EQ(LeaderStep(leader, state, Vec3(0.1, 0, 0), Vec3::Zero(), kDt * (1 + 1e-12)).status,
              StepStatus::kOk);
  }
}

TEST(Controller, AdrcOutputIsEquationFourteen) {
  // On the first step e_hat2 = z_hat = 0, so tau = B^-1 M (-K_p e) exactly (then saturated).
  const OmniParams robot;
  const ControllerParams params = PaperLeaderParams(robot, ControllerKind::kAdrc, kDt);
  ControllerState state;
  const Vec3 q(0.001, -0.002, 0.7), e(0.001, -0.002, 0.003);
  const ControlOutput out = LeaderStep(params, state, q, q - e, kDt);
  const Vec3 expected =
      InputMatrix(robot, q[2]).inverse() * MassMatrix(robot) * (-params.adrc.kp.cwiseProduct(e));
  EXPECT_LT((out.tau_nm - expected).norm(), 1e-12 * expected.norm());
  EXPECT_LT((out.error - e).norm(), 1e-15);
  // Follower, Eq. 21: tau = A_bar_F^-1 (-K_pF e_eta).
  const ControllerParams fparams = PaperFollowerParams(robot, ControllerKind::kAdrc, kDt);
  ControllerState fstate;
  const Vec3 leader(0.3, 0.3, 0.0), own(0.0, 0.0, 0.1);
  const Vec3 eta = FormationCoordinates(leader, own);
  const Vec3 eta_ref = eta - Vec3(0.002, 0.003, -0.001);
  const ControlOutput fout = FollowerStep(fparams, fstate, leader, own, eta_ref, kDt);
  const Vec3 fexpected = FollowerInputMatrix(robot, eta).inverse() *
                         (-fparams.adrc.kp.cwiseProduct(Vec3(0.002, 0.003, -0.001)));
  EXPECT_LT((fout.tau_nm - fexpected).norm(), 1e-9 * fexpected.norm());
}

}  // namespace
}  // namespace convoy::control
