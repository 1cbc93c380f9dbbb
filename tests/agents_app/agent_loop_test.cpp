// AgentLoop: the agent process's per-tick decisions, without DDS and without a clock.
#include "convoy/agents/app/agent_loop.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "convoy/agents/agent_core.hpp"
#include "convoy/control/omni_model.hpp"
#include "convoy/control/trajectory.hpp"
#include "convoy/scenario/scenario.hpp"
#include "model_robot.hpp"

namespace convoy::agents {

using domain::Assignment;
using domain::Role;
namespace {

using control::Vec3;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kTickNs = 10 * kMs;  // paper-sim step_s = 0.01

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

Assignment FollowerAssignment(int leader_id, std::uint32_t epoch = 1) {
  Assignment a;
  a.role = Role::kFollower;
  a.leader_id = leader_id;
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

Vec3 LeaderPoseAt(std::uint64_t tick) {
  const double t = static_cast<double>(tick) * 0.01;
  return Vec3(0.6 + 0.01 * t, 0.4 - 0.02 * t, 0.001 * t);
}

void ExpectSameAnswer(const domain::TorqueAnswer& a, const domain::TorqueAnswer& b) {
  EXPECT_EQ(a.tick, b.tick);
  EXPECT_EQ(a.tau_nm, b.tau_nm);
  EXPECT_EQ(a.z_hat, b.z_hat);
  EXPECT_EQ(a.e_hat2, b.e_hat2);
  EXPECT_EQ(a.reference, b.reference);
  EXPECT_EQ(a.step_status, b.step_status);
  EXPECT_EQ(a.saturated, b.saturated);
  EXPECT_EQ(a.role, b.role);
  EXPECT_EQ(a.epoch, b.epoch);
}

TEST(AgentLoopTest, WaitsForAnAssignmentAndAnswersNothing) {
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  EXPECT_EQ(loop.OnPose(Pose(1, 0, LeaderPoseAt(0)), 0), PoseVerdict::kAccepted);
  const LoopOutput out = loop.Poll(1 * kMs);
  EXPECT_FALSE(out.publish);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kWaitingAssignment);
  EXPECT_FALSE(loop.NextWakeNs(1 * kMs).has_value());
}

TEST(AgentLoopTest, LeaderMatchesAgentCoreAndDuplicateTickIsAnsweredFromCache) {
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  AgentCore reference(ParamsOf(1));
  const std::int64_t origin_ns = 0;
  loop.Assign(LeaderAssignment(), origin_ns, 0);
  reference.Assign(LeaderAssignment());

  domain::TorqueAnswer answer_of_tick1;
  std::int64_t now = 0;
  for (std::uint64_t k = 0; k < 3; ++k) {
    now += kTickNs;
    ASSERT_EQ(loop.OnPose(Pose(1, k, LeaderPoseAt(k)), now), PoseVerdict::kAccepted);
    const LoopOutput out = loop.Poll(now);
    ASSERT_TRUE(out.publish);
    EXPECT_TRUE(out.stepped);
    EXPECT_FALSE(out.duplicate);
    const AgentStep expected =
        reference.Step(static_cast<double>(k) * 0.01, LeaderPoseAt(k), Vec3::Zero(), 0.01);
    EXPECT_EQ(out.torques.tick, k);
    EXPECT_EQ(out.torques.tau_nm, expected.control.tau_nm);  // bit-identical
    EXPECT_EQ(out.torques.z_hat, expected.control.z_hat);
    EXPECT_EQ(out.torques.reference, expected.reference);
    EXPECT_EQ(out.pose_wall_ns, now);
    if (k == 1) {
      answer_of_tick1 = out.torques;
      // The plant re-sends tick 1 (its answer was lost): same torques, no second step.
      const std::uint64_t steps = loop.status().steps;
      for (int repeat = 0; repeat < 2; ++repeat) {
        ASSERT_EQ(loop.OnPose(Pose(1, 1, LeaderPoseAt(1)), now + 1), PoseVerdict::kAccepted);
        const LoopOutput dup = loop.Poll(now + 2);
        ASSERT_TRUE(dup.publish);
        EXPECT_TRUE(dup.duplicate);
        EXPECT_FALSE(dup.stepped);
        ExpectSameAnswer(dup.torques, answer_of_tick1);
      }
      EXPECT_EQ(loop.status().steps, steps);
      EXPECT_EQ(loop.status().duplicates_answered, 2u);
    }
  }
  // Tick 2 matched the reference core that stepped each tick once: the observer was not
  // stepped for the duplicates. An older tick is ignored and counted as stale.
  EXPECT_EQ(loop.status().steps, 3u);
  EXPECT_EQ(loop.OnPose(Pose(1, 0, LeaderPoseAt(0)), now + 1), PoseVerdict::kStale);
  EXPECT_FALSE(loop.Poll(now + 1).publish);
  EXPECT_EQ(loop.status().rejected.stale, 1u);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
  EXPECT_EQ(loop.status().step_status, control::StepStatus::kOk);
}

TEST(AgentLoopTest, TimeCountsFromTheAssignmentsTimeOrigin) {
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  AgentCore reference(ParamsOf(1));
  const std::int64_t origin_ns = 2'500'000'000;  // t = 0 at 2.5 s of sim time
  loop.Assign(LeaderAssignment(), origin_ns, 0);
  reference.Assign(LeaderAssignment());
  PoseSample pose = Pose(1, 300, LeaderPoseAt(300));  // stamp 3 s -> t = 0.5 s
  loop.OnPose(pose, kMs);
  const LoopOutput out = loop.Poll(kMs);
  ASSERT_TRUE(out.publish);
  const AgentStep expected = reference.Step(0.5, pose.q, Vec3::Zero(), 0.01);
  EXPECT_EQ(out.torques.reference, expected.reference);
  EXPECT_EQ(out.torques.tau_nm, expected.control.tau_nm);
}

TEST(AgentLoopTest, BadPosesAreRejectedCountedAndNeverStepped) {
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  loop.Assign(LeaderAssignment(), 0, 0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  std::int64_t now = kMs;
  EXPECT_EQ(loop.OnPose(Pose(1, 0, Vec3(nan, 0, 0)), now), PoseVerdict::kNan);
  EXPECT_EQ(loop.OnPose(Pose(1, 0, Vec3(0, 0, nan)), now), PoseVerdict::kNan);
  EXPECT_EQ(loop.OnPose(Pose(1, 0, Vec3(0, -inf, 0)), now), PoseVerdict::kInf);
  EXPECT_EQ(loop.OnPose(Pose(1, 0, Vec3(2e4, 0, 0)), now), PoseVerdict::kOutOfRange);
  EXPECT_EQ(loop.OnPose(Pose(1, 0, Vec3(0, -1.5e4, 0)), now), PoseVerdict::kOutOfRange);
  PoseSample invalid = Pose(1, 0, Vec3(0.1, 0.2, 0));
  invalid.valid = false;
  EXPECT_EQ(loop.OnPose(invalid, now), PoseVerdict::kOutOfRange);
  EXPECT_FALSE(loop.Poll(now).publish);
  EXPECT_EQ(loop.status().rejected.nan, 2u);
  EXPECT_EQ(loop.status().rejected.inf, 1u);
  EXPECT_EQ(loop.status().rejected.out_of_range, 3u);
  EXPECT_EQ(loop.status().rejected.stale, 0u);
  EXPECT_EQ(loop.status().steps, 0u);
  // Another robot's pose is not this agent's business (not counted).
  EXPECT_EQ(loop.OnPose(Pose(7, 0, Vec3(nan, 0, 0)), now), PoseVerdict::kIgnored);
  EXPECT_EQ(loop.status().rejected.nan, 2u);
  // A good pose of the same tick is then answered normally.
  EXPECT_EQ(loop.OnPose(Pose(1, 0, LeaderPoseAt(0)), now), PoseVerdict::kAccepted);
  const LoopOutput out = loop.Poll(now);
  ASSERT_TRUE(out.publish);
  EXPECT_TRUE(out.torques.tau_nm.allFinite());
  EXPECT_EQ(out.torques.step_status, control::StepStatus::kOk);
}

TEST(AgentLoopTest, APoseBeyondTheRunsLastTickIsRefusedAndDoesNotMakeRealOnesStale) {
  AgentLoopConfig config = LoopConfig(1);
  config.max_tick = 6000;
  AgentLoop loop(ParamsOf(1), config);
  loop.Assign(LeaderAssignment(), 0, 0);
  const std::int64_t now = kMs;
  EXPECT_EQ(loop.OnPose(Pose(1, std::uint64_t{1} << 36, LeaderPoseAt(0)), now),
            PoseVerdict::kOutOfRange);
  EXPECT_EQ(loop.OnPose(Pose(1, 6001, LeaderPoseAt(0)), now), PoseVerdict::kOutOfRange);
  EXPECT_EQ(loop.status().rejected.out_of_range, 2u);
  EXPECT_EQ(loop.OnPose(Pose(1, 0, LeaderPoseAt(0)), now), PoseVerdict::kAccepted);
  ASSERT_TRUE(loop.Poll(now).publish);
  EXPECT_EQ(loop.status().rejected.stale, 0u);
  EXPECT_EQ(loop.OnPose(Pose(1, 6000, LeaderPoseAt(0)), 2 * now), PoseVerdict::kAccepted);
}

TEST(AgentLoopTest, FollowerWaitsForItsLeadersPoseOfTheSameTick) {
  AgentLoop loop(ParamsOf(2), LoopConfig(2));
  AgentCore reference(ParamsOf(2));
  loop.Assign(FollowerAssignment(1), 0, 0);
  reference.Assign(FollowerAssignment(1));
  EXPECT_EQ(loop.PoseRobotIds(), (std::vector<int>{2, 1}));

  const Vec3 own0(0.85, 0.032, 0.0);
  std::int64_t now = kMs;
  // Tick 0: own pose first, the leader's 1 ms later.
  ASSERT_EQ(loop.OnPose(Pose(2, 0, own0), now), PoseVerdict::kAccepted);
  EXPECT_FALSE(loop.Poll(now).publish);
  ASSERT_TRUE(loop.NextWakeNs(now).has_value());
  EXPECT_EQ(*loop.NextWakeNs(now), now + 50 * kMs);  // the leader wait
  ASSERT_EQ(loop.OnPose(Pose(1, 0, LeaderPoseAt(0)), now + kMs), PoseVerdict::kAccepted);
  LoopOutput out = loop.Poll(now + kMs);
  ASSERT_TRUE(out.publish);
  AgentStep expected = reference.Step(0.0, own0, LeaderPoseAt(0), 0.01);
  EXPECT_EQ(out.torques.tau_nm, expected.control.tau_nm);
  EXPECT_EQ(out.torques.role, Role::kFollower);
  EXPECT_EQ(out.torques.leader_id, 1);

  // Tick 1: the leader's pose is lost; after the wait its latest (fresh) pose is used.
  now += kTickNs;
  const Vec3 own1(0.851, 0.033, 0.0);
  loop.OnPose(Pose(2, 1, own1), now);
  EXPECT_FALSE(loop.Poll(now + 49 * kMs).publish);
  out = loop.Poll(now + 50 * kMs);
  ASSERT_TRUE(out.publish);
  expected = reference.Step(0.01, own1, LeaderPoseAt(0), 0.01);
  EXPECT_EQ(out.torques.tau_nm, expected.control.tau_nm);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
}

// WantsPoseOf (which lets the agent skip a frame's other robots without building their
// samples) says yes exactly for PoseRobotIds, and OnPose ignores every other robot's pose, before
// an assignment, as a leader, as a follower and after a re-chain.
TEST(AgentLoopTest, WantsPoseOfExactlyThePoseRobotsAndOnPoseIgnoresTheOthers) {
  AgentLoop loop(ParamsOf(2), LoopConfig(2));
  const auto check = [&](const char* when) {
    const std::vector<int> wanted = loop.PoseRobotIds();
    for (int id = 0; id <= 5; ++id) {
      const bool in = std::find(wanted.begin(), wanted.end(), id) != wanted.end();
      EXPECT_EQ(loop.WantsPoseOf(id), in) << when << ", robot " << id;
      if (!in) {
        EXPECT_EQ(loop.OnPose(Pose(id, 0, LeaderPoseAt(0)), kMs), PoseVerdict::kIgnored)
            << when << ", robot " << id;
      }
    }
  };
  check("no assignment");
  loop.Assign(LeaderAssignment(1), 0, 0);
  check("leader");
  loop.Assign(FollowerAssignment(1, 2), 0, 0);
  EXPECT_TRUE(loop.WantsPoseOf(1));
  check("follower of robot 1");
  loop.Assign(FollowerAssignment(4, 3), 0, 0);
  EXPECT_TRUE(loop.WantsPoseOf(4));
  EXPECT_FALSE(loop.WantsPoseOf(1));
  check("follower of robot 4");
}

TEST(AgentLoopTest, AssignmentEpochsOlderThanTheOneInForceAreIgnored) {
  AgentLoop loop(ParamsOf(2), LoopConfig(2));
  EXPECT_EQ(loop.Assign(FollowerAssignment(1, 5), 0, 0), AgentLoop::AssignResult::kAccepted);
  EXPECT_EQ(loop.Assign(LeaderAssignment(4), 0, 0), AgentLoop::AssignResult::kOlderEpoch);
  EXPECT_EQ(loop.assignment().role, Role::kFollower);
  EXPECT_EQ(loop.status().assignments_older_epoch, 1u);
  // The same epoch again (a re-delivery) and newer ones are accepted.
  EXPECT_EQ(loop.Assign(FollowerAssignment(1, 5), 0, 0), AgentLoop::AssignResult::kAccepted);
  EXPECT_EQ(loop.Assign(LeaderAssignment(6), 0, 0), AgentLoop::AssignResult::kAccepted);
  EXPECT_EQ(loop.assignment().role, Role::kLeader);
  EXPECT_EQ(loop.status().epoch, 6u);
  EXPECT_EQ(loop.PoseRobotIds(), (std::vector<int>{2}));
  loop.RejectAssignment();
  EXPECT_EQ(loop.status().assignments_rejected, 1u);
  EXPECT_EQ(loop.assignment().epoch, 6u);
}

TEST(AgentLoopTest, OutGetsZeroTorqueWithoutAControllerStep) {
  AgentLoop loop(ParamsOf(2), LoopConfig(2));
  Assignment out_assignment;
  out_assignment.role = Role::kOut;
  out_assignment.epoch = 3;
  loop.Assign(out_assignment, 0, 0);
  for (std::uint64_t k = 0; k < 3; ++k) {
    const std::int64_t now = static_cast<std::int64_t>(k + 1) * kTickNs;
    loop.OnPose(Pose(2, k, Vec3(0.3, 0.1, 0.2)), now);
    const LoopOutput out = loop.Poll(now);
    ASSERT_TRUE(out.publish);
    EXPECT_FALSE(out.stepped);
    EXPECT_EQ(out.torques.tau_nm, Vec3::Zero());
    EXPECT_EQ(out.torques.role, Role::kOut);
    EXPECT_EQ(out.torques.epoch, 3u);
    EXPECT_FALSE(out.torques.step_status.has_value());  // STEP_NOT_RUN
  }
  EXPECT_EQ(loop.status().steps, 0u);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
  // Out needs no poses: no watchdog.
  EXPECT_FALSE(loop.Poll(10'000 * kMs).publish);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
}

using testing::ModelRobot;

TEST(AgentLoopTest, StaleLeaderPutsTheFollowerInSafeStopWhichBrakesToStandstill) {
  const AgentParams params = ParamsOf(2);
  AgentLoop loop(params, LoopConfig(2));
  loop.Assign(FollowerAssignment(1), 0, 0);
  ModelRobot robot{params.follower.robot.params(), Vec3(0.85, 0.032, 0.0), Vec3(0.6, -0.3, 0.0)};
  // The leader runs away at 0.6 m/s; the follower chases it, then the leader's pose stops.
  const auto leader_at = [](std::uint64_t k) {
    return Vec3(0.6 + 0.6 * 0.01 * static_cast<double>(k), 0.4, 0.0);
  };
  std::int64_t now = 0;
  std::uint64_t k = 0;
  const auto tick = [&](bool with_leader) {
    now += kTickNs;
    if (with_leader) loop.OnPose(Pose(1, k, leader_at(k)), now);
    loop.OnPose(Pose(2, k, robot.q), now);
    LoopOutput out = loop.Poll(now);
    for (int wakes = 0; !out.publish && wakes < 3; ++wakes) {
      // Waiting for the leader: the wall clock moves on to the next wake-up.
      const std::optional<std::int64_t> wake = loop.NextWakeNs(now);
      EXPECT_TRUE(wake.has_value());
      if (wake) now = *wake;
      out = loop.Poll(now);
    }
    EXPECT_TRUE(out.publish) << "tick " << k;
    EXPECT_TRUE(out.torques.tau_nm.allFinite());
    EXPECT_LE(out.torques.tau_nm.cwiseAbs().maxCoeff(), params.follower.robot.params().torque_limit_nm);
    robot.Step(out.torques.tau_nm, 0.01);
    ++k;
    return out;
  };
  for (int i = 0; i < 100; ++i) tick(true);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
  const double speed_at_loss = robot.Speed();
  EXPECT_GT(speed_at_loss, 0.1);

  // Leader pose gone: the follower keeps answering (the latest leader pose while fresh), then
  // enters safe stop within stale_ms (+ one leader wait) and brakes.
  bool saw_safe_stop = false;
  for (int i = 0; i < 300; ++i) {
    const LoopOutput out = tick(false);
    if (loop.status().mode == domain::AgentMode::kSafeStop) {
      if (!saw_safe_stop) {
        EXPECT_LE(now, 100 * kTickNs + 500 * kMs + 60 * kMs + kTickNs);
        EXPECT_TRUE(loop.status().leader_pose_stale);
        EXPECT_FALSE(loop.status().own_pose_stale);
      }
      saw_safe_stop = true;
      EXPECT_TRUE(out.stepped);
      EXPECT_EQ(out.torques.role, Role::kFollower);  // the assignment in force, reported
      // ... with its reference eta* (not the brake's hold pose) and the leader's last pose.
      EXPECT_EQ(out.torques.reference, control::Evaluate(PaperSim().Robot(2).formation,
                                                         0.01 * static_cast<double>(k - 1)));
      EXPECT_EQ(out.torques.leader_pose, leader_at(99));
    }
  }
  ASSERT_TRUE(saw_safe_stop);
  EXPECT_EQ(loop.status().safe_stop_entries, 1u);
  EXPECT_LT(robot.Speed(), 0.02) << "from " << speed_at_loss << " m/s";
  EXPECT_LT(std::abs(robot.qd.z()), 0.05);

  // The leader's pose returns: safe stop ends, the follower law runs again.
  for (int i = 0; i < 5; ++i) tick(true);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
  EXPECT_FALSE(loop.status().leader_pose_stale);
}

TEST(AgentLoopTest, StaleOwnPoseGivesOneZeroTorqueAnswerAndSafeStop) {
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  loop.Assign(LeaderAssignment(), 0, 0);
  std::int64_t now = 0;
  for (std::uint64_t k = 0; k < 10; ++k) {
    now += kTickNs;
    loop.OnPose(Pose(1, k, LeaderPoseAt(k) + Vec3(0.3, 0, 0)), now);
    ASSERT_TRUE(loop.Poll(now).publish);
  }
  // No pose any more: nothing happens before stale_ms, then one zero answer for tick 9.
  EXPECT_FALSE(loop.Poll(now + 500 * kMs).publish);
  const std::optional<std::int64_t> wake = loop.NextWakeNs(now + 500 * kMs);
  ASSERT_TRUE(wake.has_value());
  EXPECT_EQ(*wake, now + 500 * kMs + 1);
  LoopOutput out = loop.Poll(*wake);
  ASSERT_TRUE(out.publish);
  EXPECT_EQ(out.torques.tick, 9u);
  EXPECT_EQ(out.torques.tau_nm, Vec3::Zero());
  EXPECT_FALSE(out.torques.step_status.has_value());
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kSafeStop);
  EXPECT_TRUE(loop.status().own_pose_stale);
  EXPECT_EQ(loop.status().tau_nm, Vec3::Zero());
  EXPECT_FALSE(loop.Poll(*wake + 100 * kMs).publish);  // once
  EXPECT_FALSE(loop.NextWakeNs(*wake + 100 * kMs).has_value());

  // Poses return (a restarted plant counts from tick 0 again): a fresh controller runs.
  AgentCore reference(ParamsOf(1));
  reference.Assign(LeaderAssignment());
  now = *wake + 200 * kMs;
  loop.OnPose(Pose(1, 0, LeaderPoseAt(0)), now);
  out = loop.Poll(now);
  ASSERT_TRUE(out.publish);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
  const AgentStep expected = reference.Step(0.0, LeaderPoseAt(0), Vec3::Zero(), 0.01);
  EXPECT_EQ(out.torques.tau_nm, expected.control.tau_nm);
  EXPECT_EQ(out.torques.z_hat, expected.control.z_hat);
}

TEST(AgentLoopTest, NoPoseAfterTheAssignmentIsSafeStopWithoutAnAnswer) {
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  loop.Assign(LeaderAssignment(), 0, 1000 * kMs);
  EXPECT_FALSE(loop.Poll(1400 * kMs).publish);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
  EXPECT_FALSE(loop.Poll(1501 * kMs).publish);  // nothing answered yet: no tick to answer
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kSafeStop);
  EXPECT_TRUE(loop.status().own_pose_stale);
}

// The motor board goes away (convoy-driver says so): safe stop although the poses are fresh,
// until the board is back; then a fresh controller runs.
TEST(AgentLoopTest, ADriveFaultHoldsSafeStopUntilTheBoardIsBack) {
  AgentLoop loop(ParamsOf(1), LoopConfig(1));
  loop.SetDriveFault(true);  // no board yet when the assignment comes
  loop.Assign(LeaderAssignment(), 0, 0);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kSafeStop);
  EXPECT_TRUE(loop.status().drive_fault);
  std::int64_t now = 0;
  std::uint64_t k = 0;
  for (; k < 5; ++k) {  // fresh poses do not end it
    now += kTickNs;
    loop.OnPose(Pose(1, k, LeaderPoseAt(k) + Vec3(0.3, 0, 0)), now);
    ASSERT_TRUE(loop.Poll(now).publish);
    EXPECT_EQ(loop.status().mode, domain::AgentMode::kSafeStop) << "tick " << k;
  }
  loop.SetDriveFault(false);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kRunning);
  AgentCore reference(ParamsOf(1));
  reference.Assign(LeaderAssignment());
  now += kTickNs;
  loop.OnPose(Pose(1, k, LeaderPoseAt(k)), now);
  const LoopOutput out = loop.Poll(now);
  ASSERT_TRUE(out.publish);
  const double t_s = static_cast<double>(k) * 0.01;
  const AgentStep expected = reference.Step(t_s, LeaderPoseAt(k), Vec3::Zero(), 0.01);
  EXPECT_EQ(out.torques.tau_nm, expected.control.tau_nm) << "a fresh controller";
  // Mid-run: the board goes, the robot brakes; it comes back while the pose is stale: still
  // stopped, for the pose.
  loop.SetDriveFault(true);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kSafeStop);
  EXPECT_TRUE(loop.Poll(now + 600 * kMs).publish);  // the stale pose's zero answer
  loop.SetDriveFault(false);
  EXPECT_EQ(loop.status().mode, domain::AgentMode::kSafeStop);
  EXPECT_TRUE(loop.status().own_pose_stale);
}

TEST(AgentLoopTest, ConfigIsValidated) {
  AgentLoopConfig config = LoopConfig(1);
  config.leader_wait_ns = config.stale_ns;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
  config = LoopConfig(1);
  config.robot_id = 0;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
  EXPECT_THROW(AgentLoop(ParamsOf(1), LoopConfig(2)), std::invalid_argument);
}

}  // namespace
}  // namespace convoy::agents
