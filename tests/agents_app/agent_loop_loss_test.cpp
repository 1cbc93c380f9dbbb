// AgentLoop under loss: a gap in the own poses is bridged by predicting the observer (never
// by taking the new pose as one step after the old), a late leader pose is extrapolated and
// counted, re-sent and reordered samples never step twice, the real-time leader wait is a
// fraction of a step, and the divergence watchdog brakes, latches and clears on a new epoch.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include "convoy/agents/agent_core.hpp"
#include "convoy/agents/app/agent_loop.hpp"
#include "convoy/control/controller.hpp"
#include "convoy/control/formation.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::agents {
namespace {

using control::Vec3;
using domain::Assignment;
using domain::Role;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kTickNs = 10 * kMs;

const scenario::Scenario& PaperSim() {
  static const scenario::Scenario scenario =
      scenario::LoadScenario(std::string(CONVOY_SCENARIO_DIR) + "/paper-sim.pbtxt");
  return scenario;
}

AgentParams ParamsOf(int robot_id) {
  const scenario::Scenario& s = PaperSim();
  const scenario::RobotConfig& robot = s.Robot(robot_id);
  return AgentParams{robot_id, scenario::LeaderParams(s, robot),
                     scenario::FollowerParams(s, robot)};
}

AgentLoopConfig LoopConfig(int robot_id) {
  AgentLoopConfig config;
  config.robot_id = robot_id;
  config.step_s = PaperSim().step_s;
  return config;
}

Assignment LeaderAssignment(std::uint32_t epoch = 1) {
  Assignment a;
  a.role = Role::kLeader;
  a.trajectory = PaperSim().leader_trajectory;
  a.epoch = epoch;
  return a;
}

Assignment FollowerAssignment(std::uint32_t epoch = 1) {
  Assignment a;
  a.role = Role::kFollower;
  a.leader_id = 1;
  a.formation = PaperSim().Robot(2).formation;
  a.epoch = epoch;
  return a;
}

PoseSample Pose(int robot_id, std::uint64_t tick, const Vec3& q) {
  PoseSample p;
  p.robot_id = robot_id;
  p.tick = tick;
  p.stamp_ns = static_cast<std::int64_t>(tick) * kTickNs;
  p.q = q;
  return p;
}

Vec3 LeaderAt(std::uint64_t tick) {  // 0.5 m/s along x
  return Vec3(0.6 + 0.005 * static_cast<double>(tick), 0.4, 0.0);
}
Vec3 FollowerAt(std::uint64_t tick) { return LeaderAt(tick) + Vec3(0.25, -0.3, 0.0); }

TEST(AgentLoopLoss, AGapIsPredictedAcrossNotTakenForOneStep) {
  // Ticks 0..4, then 5..7 lost, then tick 8: the loop's observer must equal an AgentCore that
  // stepped 0..4, predicted 3 steps and stepped 8 -- not one that stepped 0..4 then 8.
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  AgentCore predicted(ParamsOf(1)), one_step(ParamsOf(1));
  loop.Assign(LeaderAssignment(), 0, 0);
  predicted.Assign(LeaderAssignment());
  one_step.Assign(LeaderAssignment());
  const auto q = [](std::uint64_t k) -> Vec3 { return LeaderAt(k) + Vec3(0.2, 0.1, 0.05); };
  LoopOutput out;
  for (const std::uint64_t k : {0u, 1u, 2u, 3u, 4u, 8u}) {
    const std::int64_t now = static_cast<std::int64_t>(k) * kTickNs;
    ASSERT_EQ(loop.OnPose(Pose(1, k, q(k)), now), PoseVerdict::kAccepted);
    out = loop.Poll(now);
    ASSERT_TRUE(out.publish);
    const double t = static_cast<double>(k) * 0.01;
    if (k == 8) predicted.Predict(3);
    const AgentStep p = predicted.Step(t, q(k), Vec3::Zero(), 0.01);
    const AgentStep o = one_step.Step(t, q(k), Vec3::Zero(), 0.01);
    EXPECT_EQ(out.torques.tau_nm, p.control.tau_nm) << k;
    if (k == 8) {
      EXPECT_GT((p.control.tau_nm - o.control.tau_nm).norm(), 1e-6);
    }
  }
  EXPECT_EQ(loop.status().gaps, 1u);
  EXPECT_EQ(loop.status().predicted_ticks, 3u);
  EXPECT_EQ(loop.status().observer_restarts, 0u);
}

TEST(AgentLoopLoss, TheTorqueThePlantReportsCorrectsTheObserverBeforeAGapIsPredicted) {
  // Ticks 0..4 answered; the answer to 4 was lost, so the board held the answer to 3 over
  // [t4, t5] and (pose 5 lost) over [t5, t6]; pose 6 says so. The loop must equal a core
  // corrected with the held torque, then predicted 1 step, then stepped at 6.
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  AgentCore reference(ParamsOf(1)), uncorrected(ParamsOf(1));
  loop.Assign(LeaderAssignment(), 0, 0);
  reference.Assign(LeaderAssignment());
  uncorrected.Assign(LeaderAssignment());
  const auto q = [](std::uint64_t k) -> Vec3 { return LeaderAt(k) + Vec3(0.2, 0.1, 0.05); };
  Vec3 sent_at_3 = Vec3::Zero(), sent_last = Vec3::Zero();
  for (const std::uint64_t k : {0u, 1u, 2u, 3u, 4u, 6u}) {
    const std::int64_t now = static_cast<std::int64_t>(k) * kTickNs;
    PoseSample pose = Pose(1, k, q(k));
    if (k > 0) pose.applied_tau_nm = k == 6 ? sent_at_3 : sent_last;  // 6: the held answer
    ASSERT_EQ(loop.OnPose(pose, now), PoseVerdict::kAccepted);
    const LoopOutput out = loop.Poll(now);
    ASSERT_TRUE(out.publish);
    const double t = static_cast<double>(k) * 0.01;
    if (k == 6) {
      reference.CorrectAppliedTorque(sent_at_3);
      reference.Predict(1);
      uncorrected.Predict(1);
    }
    const AgentStep r = reference.Step(t, q(k), Vec3::Zero(), 0.01);
    const AgentStep u = uncorrected.Step(t, q(k), Vec3::Zero(), 0.01);
    EXPECT_EQ(out.torques.tau_nm, r.control.tau_nm) << k;
    if (k == 6) {
      EXPECT_GT((r.control.z_hat - u.control.z_hat).norm(), 1e-6);
    }
    sent_last = out.torques.tau_nm;
    if (k == 3) sent_at_3 = sent_last;
  }
  EXPECT_EQ(loop.status().applied_corrections, 1u);
  EXPECT_EQ(loop.status().applied_rejected, 0u);
  // A reported torque that no board applies (NaN, past the limit) is ignored and counted.
  for (const double bad : {std::nan(""), 100.0}) {
    PoseSample pose = Pose(1, 7 + (std::isnan(bad) ? 0 : 1), q(7));
    pose.applied_tau_nm = Vec3(bad, 0.0, 0.0);
    loop.OnPose(pose, static_cast<std::int64_t>(pose.tick) * kTickNs);
    ASSERT_TRUE(loop.Poll(static_cast<std::int64_t>(pose.tick) * kTickNs).publish);
  }
  EXPECT_EQ(loop.status().applied_rejected, 2u);
  EXPECT_EQ(loop.status().applied_corrections, 1u);
}

TEST(AgentLoopLoss, AGapLongerThanTheLimitRestartsTheController) {
  AgentLoopConfig config = LoopConfig(1);
  config.max_gap_ticks = 5;
  AgentLoop loop(ParamsOf(1), config);
  loop.Assign(LeaderAssignment(), 0, 0);
  for (const std::uint64_t k : {0u, 1u, 2u, 9u}) {
    const std::int64_t now = static_cast<std::int64_t>(k) * kTickNs;
    loop.OnPose(Pose(1, k, LeaderAt(k)), now);
    ASSERT_TRUE(loop.Poll(now).publish);
  }
  EXPECT_EQ(loop.status().observer_restarts, 1u);  // 6 lost > 5
  EXPECT_EQ(loop.status().predicted_ticks, 0u);
  // Restarted: the observer starts on the new measurement (z_hat = 0 after ResetGpio + 1 step
  // is what a fresh core gives).
  AgentCore fresh(ParamsOf(1));
  fresh.Assign(LeaderAssignment());
  const AgentStep f = fresh.Step(0.09, LeaderAt(9), Vec3::Zero(), 0.01);
  EXPECT_EQ(loop.status().tau_nm, f.control.tau_nm);
}

TEST(AgentLoopLoss, ALateLeaderPoseIsExtrapolatedAndCounted) {
  AgentLoop loop(ParamsOf(2), LoopConfig(2));
  loop.Assign(FollowerAssignment(), 0, 0);
  std::int64_t now = 0;
  for (std::uint64_t k = 0; k < 5; ++k) {
    now = static_cast<std::int64_t>(k) * kTickNs;
    loop.OnPose(Pose(1, k, LeaderAt(k)), now);
    loop.OnPose(Pose(2, k, FollowerAt(k)), now);
    ASSERT_TRUE(loop.Poll(now).publish);
  }
  // Ticks 5 and 6: the leader's pose is lost; the follower answers after its wait with the
  // leader pose extrapolated at the leader's velocity (exact for this straight line).
  for (std::uint64_t k = 5; k < 7; ++k) {
    now = static_cast<std::int64_t>(k) * kTickNs;
    loop.OnPose(Pose(2, k, FollowerAt(k)), now);
    EXPECT_FALSE(loop.Poll(now).publish);  // waiting for the leader
    const std::optional<std::int64_t> wake = loop.NextWakeNs(now);
    ASSERT_TRUE(wake.has_value());
    EXPECT_EQ(*wake - now, 50 * kMs);  // lockstep: the configured wait
    const LoopOutput out = loop.Poll(*wake);
    ASSERT_TRUE(out.publish);
    EXPECT_LT((out.torques.leader_pose - LeaderAt(k)).norm(), 1e-12) << k;
  }
  EXPECT_EQ(loop.status().leader_late, 2u);
  EXPECT_EQ(loop.status().leader_extrapolated, 2u);
  EXPECT_EQ(loop.status().leader_age_ticks, 1u + 2u);
}

TEST(AgentLoopLoss, RealTimeWaitsAFractionOfAStepForTheLeader) {
  AgentLoopConfig config = LoopConfig(2);
  config.real_time = true;
  // 0.35 of 10 ms < 50 ms: past the plant's re-send of every pose a quarter step in.
  const std::int64_t wait_ns = 35 * kMs / 10;
  EXPECT_EQ(config.EffectiveLeaderWaitNs(), wait_ns);
  AgentLoop loop(ParamsOf(2), config);
  loop.Assign(FollowerAssignment(), 0, 0);
  loop.OnPose(Pose(1, 0, LeaderAt(0)), 0);
  loop.OnPose(Pose(2, 0, FollowerAt(0)), 0);
  ASSERT_TRUE(loop.Poll(0).publish);
  loop.OnPose(Pose(2, 1, FollowerAt(1)), kTickNs);
  EXPECT_FALSE(loop.Poll(kTickNs).publish);
  EXPECT_EQ(loop.NextWakeNs(kTickNs), kTickNs + wait_ns);
  EXPECT_FALSE(loop.Poll(kTickNs + wait_ns - 1).publish);
  EXPECT_TRUE(loop.Poll(kTickNs + wait_ns).publish);
  // Bad fractions are refused.
  config.real_time_leader_wait_fraction = 1.0;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
}

// One pose with a far-future tick (forged, or from another run) is taken, and the real poses
// after it are stale by their ticks. The agent is not disabled for good: once no pose it
// accepts has come for stale_ns it brakes (safe stop) and then takes any tick again, so the
// real sequence is answered again within about stale_ns.
TEST(AgentLoopLoss, AFutureTickPoseCostsAtMostTheStaleTimeNotTheRobot) {
  const AgentLoopConfig config = LoopConfig(1);
  AgentLoop loop(ParamsOf(1), config);
  loop.Assign(LeaderAssignment(), 0, 0);
  std::int64_t now_ns = 0;
  std::uint64_t k = 0;
  for (; k < 10; ++k, now_ns += kTickNs) {
    loop.OnPose(Pose(1, k, LeaderAt(k)), now_ns);
    ASSERT_TRUE(loop.Poll(now_ns).publish);
  }
  loop.OnPose(Pose(1, 1'000'000'000, LeaderAt(k)), now_ns);  // the forgery
  loop.Poll(now_ns);
  std::int64_t answered_again_ns = -1;
  for (; k < 200 && answered_again_ns < 0; ++k) {
    now_ns += kTickNs;
    const PoseVerdict verdict = loop.OnPose(Pose(1, k, LeaderAt(k)), now_ns);
    const LoopOutput out = loop.Poll(now_ns);
    if (verdict == PoseVerdict::kAccepted && out.publish && out.torques.tick == k) {
      answered_again_ns = now_ns;
    }
  }
  const std::int64_t forged_at_ns = 10 * kTickNs;
  std::printf("real ticks answered again %.0f ms after the forged pose; safe-stop entries %llu\n",
              static_cast<double>(answered_again_ns - forged_at_ns) / kMs,
              static_cast<unsigned long long>(loop.status().safe_stop_entries));
  ASSERT_GE(answered_again_ns, 0) << "the real poses were never answered again";
  EXPECT_LE(answered_again_ns - forged_at_ns, config.stale_ns + 2 * kTickNs);
  EXPECT_GE(loop.status().rejected.stale, 1u);
}

TEST(AgentLoopLoss, ReSentAndReorderedSamplesNeverStepTwice) {
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  loop.Assign(LeaderAssignment(), 0, 0);
  loop.OnPose(Pose(1, 3, LeaderAt(3)), 0);
  ASSERT_TRUE(loop.Poll(0).publish);
  loop.OnPose(Pose(1, 5, LeaderAt(5)), 1);
  loop.OnPose(Pose(1, 5, LeaderAt(5)), 2);                                  // re-sent while pending
  EXPECT_EQ(loop.OnPose(Pose(1, 4, LeaderAt(4)), 3), PoseVerdict::kStale);  // reordered
  ASSERT_TRUE(loop.Poll(4).stepped);
  EXPECT_FALSE(loop.Poll(5).stepped);
  EXPECT_EQ(loop.status().steps, 2u);
  EXPECT_EQ(loop.status().duplicates_pending, 1u);
  EXPECT_EQ(loop.status().rejected.stale, 1u);
  EXPECT_EQ(loop.status().predicted_ticks, 1u);  // tick 4 never counted as a measurement
}

TEST(AgentLoopLoss, DivergenceBrakesLatchesAndANewEpochClearsIt) {
  AgentLoopConfig config = LoopConfig(2);
  config.divergence.max_error_m = 0.5;
  config.divergence.max_error_duration_s = 0.05;  // 5 steps
  config.divergence.min_error_growth_m = 0.0;     // any growth from the start counts
  AgentLoop loop(ParamsOf(2), config);
  loop.Assign(FollowerAssignment(1), 0, 0);
  // The leader runs away from a follower that does not move (its wheels do nothing): e_d grows.
  std::uint64_t k = 0;
  std::int64_t now = 0;
  const auto tick = [&](const Vec3& leader) {
    now = static_cast<std::int64_t>(k) * kTickNs;
    loop.OnPose(Pose(1, k, leader), now);
    loop.OnPose(Pose(2, k, FollowerAt(0)), now);
    const LoopOutput out = loop.Poll(now);
    ++k;
    return out;
  };
  int tripped_at = -1;
  for (int i = 0; i < 200 && tripped_at < 0; ++i) {
    tick(LeaderAt(0) + Vec3(0.01 * i, 0, 0));
    if (loop.status().diverged) tripped_at = i;
  }
  ASSERT_GE(tripped_at, 0);
  // Expected: the first tick whose |e_d| (from the measured poses, Eq. 3) passes 0.5 m, plus
  // the 5 further steps past the bound the duration allows.
  int first_over = -1;
  for (int i = 0; i < 200 && first_over < 0; ++i) {
    const Vec3 eta =
        control::FormationCoordinates(LeaderAt(0) + Vec3(0.01 * i, 0, 0), FollowerAt(0));
    if (std::abs(eta[0] - PaperSim().Robot(2).formation.offset[0]) > 0.5) first_over = i;
  }
  EXPECT_EQ(tripped_at, first_over + 5);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kSafeStop);
  EXPECT_EQ(loop.status().divergence.cause, DivergenceTrip::Cause::kError);
  EXPECT_EQ(loop.status().safe_stop_entries, 1u);
  // Latched: back in formation, fresh poses, it still brakes (the hold law, not the follower's).
  for (int i = 0; i < 20; ++i) {
    const LoopOutput out = tick(LeaderAt(0));
    EXPECT_TRUE(out.publish);
  }
  EXPECT_TRUE(loop.status().diverged);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kSafeStop);
  // The same epoch again (a re-delivery) does not clear it; a newer one does.
  loop.Assign(FollowerAssignment(1), 0, now);
  EXPECT_TRUE(loop.status().diverged);
  loop.Assign(FollowerAssignment(2), 0, now);
  EXPECT_FALSE(loop.status().diverged);
  EXPECT_EQ(loop.status().divergence.cause, DivergenceTrip::Cause::kNone);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
  tick(LeaderAt(0));
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
}

}  // namespace
}  // namespace convoy::agents
