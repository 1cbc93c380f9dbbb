// HealthMonitor under a real network: a stall of the supervisor's own loop suspends the
// judgement for one lease (the losses Fast DDS reports right after the resume are suspect),
// and a supervisor that restarts or takes over continues from the formation on the bus, at an
// epoch above all seen, judging its robots with the recovered grace (not the startup grace).
// The clock is injected: every call takes the monotonic time in seconds.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "chain_robots.hpp"
#include "convoy/supervisor/health_monitor.hpp"

namespace convoy::supervisor {
namespace {

using domain::EventKind;
using domain::Role;

constexpr double kStartS = 100.0;

HealthConfig Config() {
  HealthConfig config;
  config.startup_grace_s = 15.0;
  config.lease_s = 0.5;
  config.stall_threshold_s = 1.0;
  config.recovered_grace_s = 1.0;
  return config;
}

HealthMonitor Chain(int n, const HealthConfig& config = Config()) {
  return HealthMonitor(FormationPlan(testing::ChainRobots(n), control::Circle{}), config, kStartS);
}

int Count(const HealthOutcome& outcome, EventKind kind) {
  int count = 0;
  for (const SupervisorEvent& event : outcome.events) count += event.kind == kind ? 1 : 0;
  return count;
}

// The loop wakes every 50 ms from `from_s` to `to_s` (exclusive), with every robot alive.
void Serve(HealthMonitor& monitor, int n, double from_s, double to_s) {
  for (double now_s = from_s; now_s < to_s; now_s += 0.05) {
    EXPECT_TRUE(monitor.OnLoopWake(now_s).empty()) << now_s;
    for (int id = 1; id <= n; ++id) EXPECT_TRUE(monitor.OnAlive(id, now_s).empty());
    EXPECT_TRUE(monitor.Tick(now_s).empty());
  }
}

TEST(HealthMonitorStall, StallEventThenLossesAfterTheResumeAreOnlySuspect) {
  HealthMonitor monitor = Chain(10);
  Serve(monitor, 10, kStartS, kStartS + 2.0);
  const double resume_s = kStartS + 2.0 + 3.0;  // SIGSTOP for 3 s
  const HealthOutcome wake = monitor.OnLoopWake(resume_s);
  ASSERT_EQ(wake.events.size(), 1u);
  EXPECT_EQ(wake.events[0].kind, EventKind::kSupervisorStall);
  EXPECT_NE(wake.events[0].detail.find("stalled 3.0"), std::string::npos) << wake.events[0].detail;
  EXPECT_TRUE(wake.publish.empty());
  EXPECT_TRUE(monitor.judgement_suspended());

  // Fast DDS, its timers stopped too, reports every robot lost and its deadline missed.
  for (int id = 1; id <= 10; ++id) {
    EXPECT_TRUE(monitor.OnLost(id, resume_s + 0.01, "status liveliness lost").empty()) << id;
    EXPECT_TRUE(monitor.OnLost(id, resume_s + 0.02, "status deadline missed").empty()) << id;
  }
  // Within the lease, everybody but robot 7 speaks again.
  for (int id = 1; id <= 10; ++id) {
    if (id != 7) {
      EXPECT_TRUE(monitor.OnAlive(id, resume_s + 0.2).empty());
    }
  }
  EXPECT_TRUE(monitor.Tick(resume_s + 0.3).empty());  // still within the lease
  EXPECT_EQ(monitor.plan().epoch(), 1u);

  // One lease after the resume: robot 7 alone is lost, and re-chained around.
  const HealthOutcome verdict = monitor.Tick(resume_s + 0.5);
  EXPECT_FALSE(monitor.judgement_suspended());
  EXPECT_EQ(Count(verdict, EventKind::kRobotLost), 1);
  ASSERT_FALSE(verdict.events.empty());
  EXPECT_EQ(verdict.events[0].robot_id, 7);
  EXPECT_NE(verdict.events[0].detail.find("after the supervisor's stall"), std::string::npos);
  EXPECT_EQ(verdict.publish, (std::vector<int>{7, 8, 9, 10}));  // 9 and 10 behind the change
  EXPECT_EQ(monitor.plan().AssignmentOf(8).leader_id, 6);
  EXPECT_EQ(monitor.plan().epoch(), 2u);
  for (int id = 1; id <= 10; ++id) {
    EXPECT_EQ(monitor.health(id), id == 7 ? RobotHealth::kLost : RobotHealth::kAlive) << id;
  }
  // Back to normal judgement: a loss is a loss at once.
  EXPECT_EQ(
      Count(monitor.OnLost(3, resume_s + 1.0, "status liveliness lost"), EventKind::kRobotLost), 1);
}

TEST(HealthMonitorStall, ShortWakeGapsAreNoStall) {
  HealthMonitor monitor = Chain(3);
  EXPECT_TRUE(monitor.OnLoopWake(kStartS).empty());
  EXPECT_TRUE(monitor.OnLoopWake(kStartS + 0.99).empty());  // just under the threshold
  EXPECT_FALSE(monitor.judgement_suspended());
  EXPECT_EQ(Count(monitor.OnLoopWake(kStartS + 2.0), EventKind::kSupervisorStall), 1);
}

TEST(HealthMonitorStall, StartupGraceDoesNotExpireDuringTheSuspension) {
  HealthConfig config = Config();
  config.startup_grace_s = 2.0;
  HealthMonitor monitor = Chain(2, config);
  EXPECT_TRUE(monitor.OnLoopWake(kStartS).empty());
  // Stalled from start + 0 to start + 5: the grace ran out meanwhile.
  EXPECT_EQ(Count(monitor.OnLoopWake(kStartS + 5.0), EventKind::kSupervisorStall), 1);
  EXPECT_TRUE(monitor.Tick(kStartS + 5.0).empty());
  EXPECT_TRUE(monitor.OnAlive(1, kStartS + 5.2).empty());
  // Robot 1 spoke within the lease after the resume; robot 2 did not.
  const HealthOutcome verdict = monitor.Tick(kStartS + 5.5);
  EXPECT_EQ(Count(verdict, EventKind::kRobotLost), 1);
  EXPECT_EQ(monitor.health(1), RobotHealth::kAlive);
  EXPECT_EQ(monitor.health(2), RobotHealth::kLost);
}

KnownAssignment Known(int id, Role role, int leader_id, std::uint32_t epoch) {
  KnownAssignment known;
  known.robot_id = id;
  known.assignment.role = role;
  known.assignment.leader_id = leader_id;
  known.assignment.epoch = epoch;
  return known;
}

// The bus after robot 3 of a chain of 5 was lost at epoch 4: 3 out, 4 follows 2.
std::vector<KnownAssignment> BusWithRobot3Out() {
  return {Known(1, Role::kLeader, 0, 1), Known(2, Role::kFollower, 1, 1),
          Known(3, Role::kOut, 0, 4), Known(4, Role::kFollower, 2, 4),
          Known(5, Role::kFollower, 4, 1)};
}

TEST(HealthMonitorRecover, ContinuesFromTheBusAtTheNextEpochNeverTheScenarioChain) {
  HealthMonitor monitor = Chain(5);
  const HealthOutcome recovered = monitor.Recover(BusWithRobot3Out(), kStartS + 0.5);
  EXPECT_EQ(recovered.publish, (std::vector<int>{1, 2, 3, 4, 5}));
  EXPECT_EQ(monitor.plan().epoch(), 5u);  // the highest seen + 1
  EXPECT_EQ(monitor.plan().AssignmentOf(3).role, Role::kOut);
  EXPECT_EQ(monitor.plan().AssignmentOf(4).leader_id, 2);
  EXPECT_EQ(monitor.plan().AssignmentOf(5).leader_id, 4);
  EXPECT_EQ(monitor.health(3), RobotHealth::kLost);
  EXPECT_TRUE(monitor.startup_grace_over());
  // Robot 3 comes back: it rejoins, at a newer epoch still.
  const HealthOutcome back = monitor.OnAlive(3, kStartS + 0.6);
  EXPECT_EQ(Count(back, EventKind::kRobotRejoined), 1);
  EXPECT_EQ(monitor.plan().AssignmentOf(4).leader_id, 3);
  EXPECT_EQ(monitor.plan().epoch(), 6u);
}

TEST(HealthMonitorRecover, ADeadRobotOfTheRecoveredChainIsLostWithinTheRecoveredGrace) {
  HealthMonitor monitor = Chain(5);  // startup grace 15 s
  const double recovered_s = kStartS + 0.5;
  monitor.Recover(BusWithRobot3Out(), recovered_s);
  for (int id : {1, 2, 4}) EXPECT_TRUE(monitor.OnAlive(id, recovered_s + 0.1).empty());
  EXPECT_TRUE(monitor.Tick(recovered_s + 0.9).empty());
  // Robot 5 (following 4) never speaks: lost one recovered grace after the recovery.
  const HealthOutcome lost = monitor.Tick(recovered_s + 1.0);
  EXPECT_EQ(Count(lost, EventKind::kRobotLost), 1);
  ASSERT_FALSE(lost.events.empty());
  EXPECT_EQ(lost.events[0].robot_id, 5);
  EXPECT_EQ(monitor.plan().AssignmentOf(5).role, Role::kOut);
  EXPECT_EQ(monitor.plan().epoch(), 6u);
}

TEST(HealthMonitorRecover, ARobotNotHeardOfWhileRecoveringIsLostAtOnce) {
  std::vector<KnownAssignment> bus = BusWithRobot3Out();
  bus.pop_back();  // robot 5: neither status nor assignment
  HealthMonitor monitor = Chain(5);
  const HealthOutcome recovered = monitor.Recover(bus, kStartS);
  EXPECT_EQ(Count(recovered, EventKind::kRobotLost), 1);
  ASSERT_FALSE(recovered.events.empty());
  EXPECT_EQ(recovered.events[0].robot_id, 5);
  EXPECT_EQ(monitor.health(5), RobotHealth::kLost);
  EXPECT_EQ(monitor.plan().AssignmentOf(5).role, Role::kOut);
  EXPECT_EQ(monitor.plan().epoch(), 5u);
  // Alive after all: it rejoins behind 4.
  EXPECT_EQ(Count(monitor.OnAlive(5, kStartS + 0.3), EventKind::kRobotRejoined), 1);
  EXPECT_EQ(monitor.plan().AssignmentOf(5).leader_id, 4);
}

TEST(HealthMonitorRecover, ADifferingRecoveredAssignmentIsRepublishedWithOneBump) {
  // Robot 4's status still shows the old chain (follower of 3) although 3 is out.
  std::vector<KnownAssignment> bus = BusWithRobot3Out();
  bus[3] = Known(4, Role::kFollower, 3, 3);
  HealthMonitor monitor = Chain(5);
  EXPECT_EQ(monitor.Recover(bus, kStartS).publish.size(), 5u);
  EXPECT_EQ(monitor.plan().epoch(), 5u);  // highest seen 4, one bump
  EXPECT_EQ(monitor.plan().AssignmentOf(4).leader_id, 2);
}

TEST(HealthMonitorRecover, NothingOnTheBusChangesNothing) {
  HealthMonitor monitor = Chain(3);
  EXPECT_TRUE(monitor.Recover({Known(1, Role::kOut, 0, 0)}, kStartS).empty());
  EXPECT_TRUE(monitor.Recover({}, kStartS).empty());
  EXPECT_EQ(monitor.plan().epoch(), 1u);
  EXPECT_FALSE(monitor.startup_grace_over());
  EXPECT_EQ(monitor.health(1), RobotHealth::kAwaited);
}

TEST(HealthMonitorConfig, BadValuesAreRejectedNamingTheField) {
  HealthConfig config = Config();
  config.lease_s = 0.0;
  try {
    Chain(2, config);
    FAIL() << "lease_s 0 accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("lease_s: expected"), std::string::npos);
  }
  config = Config();
  config.stall_threshold_s = -1.0;
  EXPECT_THROW(Chain(2, config), std::invalid_argument);
}

}  // namespace
}  // namespace convoy::supervisor
