// Closed loops on model (2) with the paper's Section 5.1 scenario: the leader tracks the
// Lissajous under psi_L, the follower keeps eta* = (0.4, pi/4, 0) under psi_F, with GPIO-ADRC
// (Eq. 14, 21) and with the super-twisting baseline. The plant is Eq. 2 integrated by RK4 at
// 10 substeps per 0.01 s control step, torques held over the step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "convoy/control/angles.hpp"
#include "convoy/control/controller.hpp"
#include "convoy/control/formation.hpp"
#include "convoy/control/trajectory.hpp"
#include "test_support.hpp"

namespace convoy::control {
namespace {

constexpr double kDt = 0.01;
constexpr double kDuration = 60.0;
constexpr double kWindowStart = 50.0;  // "after 60 s": statistics over the last 10 s
constexpr int kPlantSubsteps = 10;

struct ConvoyRun {
  int rejected_steps = 0;
  // Over the last 10 s.
  double leader_position_rms_m = 0, leader_heading_rms_rad = 0, leader_max_position_m = 0;
  double e_d_rms_m = 0, e_alpha_rms_rad = 0, e_theta_rms_rad = 0;
  double e_d_max_m = 0, e_alpha_max_rad = 0, e_theta_max_rad = 0;
  // The paper's indices (Fig. 6-7) over the whole run.
  double j_e_d = 0, j_e_alpha_theta = 0, j_tau_leader = 0, j_tau_follower = 0;
};

ConvoyRun RunPaperConvoy(ControllerKind kind) {
  const OmniParams robot;
  const ControllerParams leader_params = PaperLeaderParams(robot, kind, kDt);
  const ControllerParams follower_params = PaperFollowerParams(robot, kind, kDt);
  const Trajectory lissajous = Lissajous{};
  const FormationReference eta_reference;  // (0.4, pi/4, 0)
  testing::RobotState leader, follower;
  leader.q = Vec3(0.6, 0.4, 0.0);
  follower.q = Vec3(0.85, 0.032, 0.0);
  ControllerState leader_state, follower_state;
  ConvoyRun run;
  int window_samples = 0;
  const int steps = static_cast<int>(std::lround(kDuration / kDt));
  for (int k = 0; k < steps; ++k) {
    const double t = k * kDt;
    const ControlOutput l =
        LeaderStep(leader_params, leader_state, leader.q, Evaluate(lissajous, t).q, kDt);
    const ControlOutput f = FollowerStep(follower_params, follower_state, leader.q, follower.q,
                                         Evaluate(eta_reference, t), kDt);
    if (l.status != StepStatus::kOk || f.status != StepStatus::kOk) ++run.rejected_steps;
    run.j_e_d += f.error[0] * f.error[0] * kDt;
    run.j_e_alpha_theta += (f.error[1] * f.error[1] + f.error[2] * f.error[2]) * kDt;
    run.j_tau_leader += l.tau_nm.squaredNorm() * kDt;
    run.j_tau_follower += f.tau_nm.squaredNorm() * kDt;
    if (t >= kWindowStart) {
      ++window_samples;
      const double position = l.error.head<2>().norm();
      run.leader_position_rms_m += position * position;
      run.leader_heading_rms_rad += l.error[2] * l.error[2];
      run.leader_max_position_m = std::max(run.leader_max_position_m, position);
      run.e_d_rms_m += f.error[0] * f.error[0];
      run.e_alpha_rms_rad += f.error[1] * f.error[1];
      run.e_theta_rms_rad += f.error[2] * f.error[2];
      run.e_d_max_m = std::max(run.e_d_max_m, std::abs(f.error[0]));
      run.e_alpha_max_rad = std::max(run.e_alpha_max_rad, std::abs(f.error[1]));
      run.e_theta_max_rad = std::max(run.e_theta_max_rad, std::abs(f.error[2]));
    }
    leader = testing::StepPlant(robot, leader, l.tau_nm, testing::PaperLeaderDisturbance, t, kDt,
                                kPlantSubsteps);
    follower = testing::StepPlant(robot, follower, f.tau_nm, testing::PaperFollowerDisturbance, t,
                                  kDt, kPlantSubsteps);
  }
  for (double* rms : {&run.leader_position_rms_m, &run.leader_heading_rms_rad, &run.e_d_rms_m,
                      &run.e_alpha_rms_rad, &run.e_theta_rms_rad}) {
    *rms = std::sqrt(*rms / window_samples);
  }
  std::printf(
      "[ measured ] %-12s leader rms |e_xy| %.3e m (max %.3e), rms e_theta %.3e rad\n"
      "[ measured ] %-12s follower rms e_d %.3e m (max %.3e), e_alpha %.3e rad (max %.3e), "
      "e_theta %.3e rad (max %.3e)\n"
      "[ measured ] %-12s J(e_d) %.4e  J(e_alpha,e_theta) %.4e  J(tau_L) %.4e  J(tau_F) %.4e\n",
      ToString(kind), run.leader_position_rms_m, run.leader_max_position_m,
      run.leader_heading_rms_rad, ToString(kind), run.e_d_rms_m, run.e_d_max_m, run.e_alpha_rms_rad,
      run.e_alpha_max_rad, run.e_theta_rms_rad, run.e_theta_max_rad, ToString(kind), run.j_e_d,
      run.j_e_alpha_theta, run.j_tau_leader, run.j_tau_follower);
  return run;
}

const ConvoyRun& AdrcRun() {
  static const ConvoyRun run = RunPaperConvoy(ControllerKind::kAdrc);
  return run;
}

const ConvoyRun& SlidingModeRun() {
  static const ConvoyRun run = RunPaperConvoy(ControllerKind::kSlidingMode);
  return run;
}

TEST(ClosedLoop, AdrcLeaderTracksLissajousUnderPaperDisturbance) {
  const ConvoyRun& run = AdrcRun();
  EXPECT_EQ(run.rejected_steps, 0);
  // Measured: rms 0.62 mm (max 0.87 mm), heading 0.88 mrad.
  EXPECT_LT(run.leader_position_rms_m, 1e-3);
  EXPECT_LT(run.leader_max_position_m, 1.5e-3);
  EXPECT_LT(run.leader_heading_rms_rad, 2e-3);
}

TEST(ClosedLoop, SlidingModeLeaderTracksLissajousUnderPaperDisturbance) {
  const ConvoyRun& run = SlidingModeRun();
  EXPECT_EQ(run.rejected_steps, 0);
  // Measured: rms 2.95 mm (max 3.45 mm), heading 3.5 mrad.
  EXPECT_LT(run.leader_position_rms_m, 6e-3);
  EXPECT_LT(run.leader_heading_rms_rad, 7e-3);
}

TEST(ClosedLoop, AdrcFollowerKeepsFormation) {
  const ConvoyRun& run = AdrcRun();
  // Measured: e_d rms 0.50 mm (max 0.61 mm), e_alpha 0.91 mrad, e_theta 0.91 mrad, from
  // e_d(0) = 45 mm, e_alpha(0) = -2.95 rad.
  EXPECT_LT(run.e_d_rms_m, 1e-3);
  EXPECT_LT(run.e_d_max_m, 1.5e-3);
  EXPECT_LT(run.e_alpha_rms_rad, 3e-3);
  EXPECT_LT(run.e_theta_rms_rad, 3e-3);
}

TEST(ClosedLoop, SlidingModeFollowerKeepsFormation) {
  const ConvoyRun& run = SlidingModeRun();
  // Measured: e_d rms 1.9 mm (max 3.0 mm), e_alpha 21.5 mrad, e_theta 2.1 mrad.
  EXPECT_EQ(run.rejected_steps, 0);
  EXPECT_LT(run.e_d_rms_m, 4e-3);
  EXPECT_LT(run.e_alpha_rms_rad, 5e-2);
  EXPECT_LT(run.e_theta_rms_rad, 5e-3);
}

TEST(ClosedLoop, AdrcHasSmallerDistanceIndexThanSlidingMode) {
  // The paper's claim (Section 5.1, Fig. 6): J(e_d) = int e_d^2 dt is smaller with GPIO-ADRC.
  // Measured: 1.06e-3 (ADRC) vs 7.36e-3 (SM) m^2 s.
  EXPECT_LT(AdrcRun().j_e_d, SlidingModeRun().j_e_d);
  // Also the paper's: sliding mode spends more leader energy J(tau_L) (measured 4.86 vs 3.34).
  EXPECT_LT(AdrcRun().j_tau_leader, SlidingModeRun().j_tau_leader);
}

}  // namespace
}  // namespace convoy::control
