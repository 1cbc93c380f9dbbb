// HealthMonitor: the supervisor's health bookkeeping, without DDS and without a clock.
#include "convoy/supervisor/health_monitor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "chain_robots.hpp"

namespace convoy::supervisor {
namespace {

using domain::Role;

constexpr double kGraceS = 10.0;

// A chain 1 <- 2 <- ... <- n.
HealthMonitor Chain(int n, double rejoin_hold_s = 0.0) {
  return HealthMonitor(FormationPlan(testing::ChainRobots(n), control::Circle{}), kGraceS,
                       /*start_s=*/100.0, rejoin_hold_s);
}

void AllAlive(HealthMonitor& monitor, int n) {
  for (int id = 1; id <= n; ++id) EXPECT_TRUE(monitor.OnAlive(id, 100.5).empty());
}

std::vector<std::string> Kinds(const HealthOutcome& outcome) {
  std::vector<std::string> kinds;
  for (const SupervisorEvent& event : outcome.events) kinds.push_back(domain::ToString(event.kind));
  return kinds;
}

const SupervisorEvent* FindEvent(const HealthOutcome& outcome, const std::string& kind,
                                 int robot_id) {
  for (const SupervisorEvent& event : outcome.events) {
    if (domain::ToString(event.kind) == kind && event.robot_id == robot_id) return &event;
  }
  return nullptr;
}

const SupervisorEvent* FindEvent(const HealthOutcome& outcome, domain::EventKind kind,
                                 int robot_id) {
  return FindEvent(outcome, domain::ToString(kind), robot_id);
}

TEST(HealthMonitor, StartsWithTheConfiguredFormationAwaitingEveryRobot) {
  HealthMonitor monitor = Chain(4);
  for (int id = 1; id <= 4; ++id) {
    EXPECT_EQ(monitor.health(id), RobotHealth::kAwaited);
    EXPECT_TRUE(monitor.plan().IsPresent(id));
  }
  EXPECT_EQ(monitor.plan().AssignmentOf(3).leader_id, 2);
  EXPECT_EQ(monitor.plan().epoch(), 1u);
  AllAlive(monitor, 4);  // first signs of life change nothing
  EXPECT_EQ(monitor.health(2), RobotHealth::kAlive);
  EXPECT_EQ(monitor.plan().epoch(), 1u);
}

TEST(HealthMonitor, LostRobotIsRechainedAroundAndPublished) {
  HealthMonitor monitor = Chain(10);
  AllAlive(monitor, 10);
  const HealthOutcome lost = monitor.OnLost(5, 101.0, "status liveliness lost");
  // 5 and 6 changed; 7 to 10, behind the change, get the new epoch too (unchanged).
  EXPECT_EQ(lost.publish, (std::vector<int>{5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(lost.changes.size(), 2u);
  EXPECT_EQ(Kinds(lost), (std::vector<std::string>{"robot_lost", "rechained", "rechained"}));
  EXPECT_EQ(lost.events[0].robot_id, 5);
  EXPECT_EQ(lost.events[0].detail, "status liveliness lost");
  const SupervisorEvent* rechained = FindEvent(lost, domain::EventKind::kRechained, 6);
  ASSERT_NE(rechained, nullptr);
  EXPECT_EQ(rechained->detail, "follower of 5 -> follower of 4");
  EXPECT_EQ(monitor.plan().AssignmentOf(5).role, Role::kOut);
  EXPECT_EQ(monitor.plan().AssignmentOf(6).leader_id, 4);
  EXPECT_EQ(monitor.plan().epoch(), 2u);
  EXPECT_EQ(monitor.health(5), RobotHealth::kLost);

  // Losing it again (deadline miss after the liveliness loss) changes nothing.
  EXPECT_TRUE(monitor.OnLost(5, 101.5, "status deadline missed").empty());
  EXPECT_EQ(monitor.plan().epoch(), 2u);
}

TEST(HealthMonitor, RegainedRobotIsReinserted) {
  HealthMonitor monitor = Chain(10);
  AllAlive(monitor, 10);
  monitor.OnLost(5, 101.0, "status liveliness lost");
  const HealthOutcome back = monitor.OnAlive(5, 102.0);
  EXPECT_EQ(back.publish, (std::vector<int>{5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(monitor.plan().AssignmentOf(10).epoch, 3u);
  EXPECT_EQ(Kinds(back), (std::vector<std::string>{"robot_rejoined", "rechained", "rechained"}));
  EXPECT_EQ(monitor.plan().AssignmentOf(5).role, Role::kFollower);
  EXPECT_EQ(monitor.plan().AssignmentOf(5).leader_id, 4);
  EXPECT_EQ(monitor.plan().AssignmentOf(6).leader_id, 5);
  EXPECT_EQ(monitor.plan().epoch(), 3u);
  EXPECT_EQ(monitor.health(5), RobotHealth::kAlive);
  EXPECT_TRUE(monitor.OnAlive(5, 102.1).empty());  // further statuses change nothing
}

// With a rejoin hold, a lost robot comes back only after being alive that long without being
// lost again: a flapping robot does not re-chain its neighbours on every flap.
TEST(HealthMonitor, LostRobotRejoinsOnlyAfterTheHold) {
  HealthMonitor monitor = Chain(4, /*rejoin_hold_s=*/1.0);
  AllAlive(monitor, 4);
  EXPECT_EQ(Kinds(monitor.OnLost(3, 101.0, "status liveliness lost")),
            (std::vector<std::string>{"robot_lost", "rechained", "rechained"}));
  // Alive again, then lost within the hold: no event, no re-chaining, the hold starts over.
  EXPECT_TRUE(monitor.OnAlive(3, 102.0).empty());
  EXPECT_TRUE(monitor.Tick(102.5).empty());
  EXPECT_TRUE(monitor.OnLost(3, 102.6, "status liveliness lost").empty());
  EXPECT_TRUE(monitor.OnAlive(3, 102.7).empty());
  EXPECT_TRUE(monitor.Tick(103.5).empty());  // 0.8 s since the last sign of life began
  EXPECT_EQ(monitor.health(3), RobotHealth::kLost);
  EXPECT_EQ(monitor.plan().AssignmentOf(4).leader_id, 2);
  // Alive for the whole hold: it rejoins (from the periodic Tick, or a status sample).
  const HealthOutcome back = monitor.Tick(103.7);
  EXPECT_EQ(Kinds(back), (std::vector<std::string>{"robot_rejoined", "rechained", "rechained"}));
  ASSERT_NE(FindEvent(back, "robot_rejoined", 3), nullptr);
  EXPECT_EQ(FindEvent(back, "robot_rejoined", 3)->detail, "alive again for 1 s");
  EXPECT_EQ(monitor.health(3), RobotHealth::kAlive);
  EXPECT_EQ(monitor.plan().AssignmentOf(4).leader_id, 3);
  EXPECT_TRUE(monitor.Tick(104.0).empty());
}

TEST(HealthMonitor, LostRootHandsTheTrajectoryToItsFollower) {
  HealthMonitor monitor = Chain(3);
  AllAlive(monitor, 3);
  const HealthOutcome lost = monitor.OnLost(1, 101.0, "status liveliness lost");
  EXPECT_EQ(monitor.plan().AssignmentOf(2).role, Role::kLeader);
  EXPECT_EQ(monitor.plan().AssignmentOf(3).leader_id, 2);
  EXPECT_EQ(lost.publish, (std::vector<int>{1, 2, 3}));  // 3 follows 2 still, behind the change
}

TEST(HealthMonitor, RemovedRobotStaysOutWhileAliveUntilReinserted) {
  HealthMonitor monitor = Chain(10);
  AllAlive(monitor, 10);
  const HealthOutcome removed = monitor.Remove(3, 77);
  EXPECT_EQ(removed.publish, (std::vector<int>{3, 4, 5, 6, 7, 8, 9, 10}));
  ASSERT_FALSE(removed.events.empty());
  const SupervisorEvent& accepted = removed.events.back();
  EXPECT_EQ(accepted.kind, domain::EventKind::kCommand);
  EXPECT_EQ(accepted.robot_id, 3);
  EXPECT_EQ(DetailValue(accepted.detail, "request"), 77u);
  EXPECT_EQ(DetailValue(accepted.detail, "epoch"), 2u);
  EXPECT_EQ(DetailValue(accepted.detail, "changed"), 2u);
  EXPECT_EQ(monitor.plan().AssignmentOf(4).leader_id, 2);
  EXPECT_TRUE(monitor.removed(3));

  // Still alive: its statuses, even liveliness lost and regained, do not bring it back.
  EXPECT_TRUE(monitor.OnAlive(3, 101.0).empty());
  monitor.OnLost(3, 101.5, "status liveliness lost");
  const HealthOutcome alive_again = monitor.OnAlive(3, 102.0);
  EXPECT_TRUE(alive_again.publish.empty());
  EXPECT_EQ(monitor.plan().AssignmentOf(3).role, Role::kOut);
  EXPECT_EQ(monitor.plan().epoch(), 2u);
  // Removing it again is accepted and changes nothing.
  EXPECT_EQ(DetailValue(monitor.Remove(3, 78).events.back().detail, "changed"), 0u);

  const HealthOutcome reinserted = monitor.Reinsert(3, 79);
  EXPECT_EQ(reinserted.publish, (std::vector<int>{3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(reinserted.events.back().kind, domain::EventKind::kCommand);
  EXPECT_EQ(monitor.plan().AssignmentOf(3).leader_id, 2);
  EXPECT_EQ(monitor.plan().AssignmentOf(4).leader_id, 3);
  EXPECT_FALSE(monitor.removed(3));
}

TEST(HealthMonitor, ReinsertingALostRobotWaitsForItToBeAlive) {
  HealthMonitor monitor = Chain(4);
  AllAlive(monitor, 4);
  monitor.Remove(2, 1);
  monitor.OnLost(2, 101.0, "status liveliness lost");
  const HealthOutcome reinserted = monitor.Reinsert(2, 2);
  EXPECT_TRUE(reinserted.publish.empty());
  EXPECT_EQ(DetailValue(reinserted.events.back().detail, "changed"), 0u);
  EXPECT_FALSE(monitor.plan().IsPresent(2));
  const HealthOutcome back = monitor.OnAlive(2, 102.0);
  EXPECT_EQ(back.publish, (std::vector<int>{2, 3, 4}));
  EXPECT_TRUE(monitor.plan().IsPresent(2));
}

TEST(HealthMonitor, StartupGraceMarksSilentRobotsLostOnce) {
  HealthMonitor monitor = Chain(4);
  monitor.OnAlive(1, 101.0);
  monitor.OnAlive(2, 101.0);
  monitor.OnAlive(4, 101.0);
  EXPECT_TRUE(monitor.Tick(100.0 + kGraceS - 0.01).empty());
  EXPECT_FALSE(monitor.startup_grace_over());
  const HealthOutcome over = monitor.Tick(100.0 + kGraceS);
  EXPECT_TRUE(monitor.startup_grace_over());
  EXPECT_EQ(over.publish, (std::vector<int>{3, 4}));
  const SupervisorEvent* lost = FindEvent(over, domain::EventKind::kRobotLost, 3);
  ASSERT_NE(lost, nullptr);
  EXPECT_NE(lost->detail.find("startup grace"), std::string::npos) << lost->detail;
  EXPECT_EQ(monitor.health(3), RobotHealth::kLost);
  EXPECT_EQ(monitor.plan().AssignmentOf(4).leader_id, 2);
  EXPECT_TRUE(monitor.Tick(200.0).empty());
  // It comes up late: rejoins.
  monitor.OnAlive(3, 201.0);
  EXPECT_EQ(monitor.plan().AssignmentOf(4).leader_id, 3);
}

// Startup admission: before every robot is alive, a liveliness or deadline loss is a startup
// flap (a loaded host starving processes past the lease), not a loss: nobody is re-chained.
TEST(HealthMonitor, StartupFlapsBeforeAdmissionRechainNobody) {
  HealthMonitor monitor = Chain(4);
  for (int id = 1; id <= 3; ++id) EXPECT_TRUE(monitor.OnAlive(id, 100.5).empty());
  EXPECT_FALSE(monitor.admitted());
  EXPECT_TRUE(monitor.OnLost(2, 101.0, "status liveliness lost").empty());
  EXPECT_TRUE(monitor.OnLost(2, 101.1, "status deadline missed").empty());
  EXPECT_EQ(monitor.health(2), RobotHealth::kAwaited);
  EXPECT_TRUE(monitor.plan().IsPresent(2));
  EXPECT_EQ(monitor.plan().AssignmentOf(3).leader_id, 2);
  EXPECT_EQ(monitor.startup_flaps(), 1u);  // the deadline miss of an awaited robot is no flap
  EXPECT_TRUE(monitor.OnAlive(2, 101.2).empty());
  EXPECT_EQ(monitor.health(2), RobotHealth::kAlive);
  EXPECT_FALSE(monitor.admitted());
  EXPECT_TRUE(monitor.OnAlive(4, 101.3).empty());  // the last one matched: admitted
  ASSERT_TRUE(monitor.admitted());
  EXPECT_EQ(monitor.admitted_s(), 101.3);
  EXPECT_EQ(monitor.plan().epoch(), 1u);
  // Admitted: a loss is a loss.
  const HealthOutcome lost = monitor.OnLost(2, 102.0, "status liveliness lost");
  EXPECT_EQ(Kinds(lost), (std::vector<std::string>{"robot_lost", "rechained", "rechained"}));
  EXPECT_EQ(monitor.plan().AssignmentOf(3).leader_id, 1);
}

TEST(HealthMonitor, AdmissionAfterRunStartWaitsForThePlantsTickZero) {
  HealthConfig config;
  config.startup_grace_s = kGraceS;
  config.admit_after_run_start = true;
  HealthMonitor monitor(FormationPlan(testing::ChainRobots(3), control::Circle{}), config, 100.0);
  for (int id = 1; id <= 3; ++id) monitor.OnAlive(id, 100.5);
  EXPECT_TRUE(monitor.Tick(101.0).empty());
  EXPECT_FALSE(monitor.admitted());  // every robot alive, but the run has not started
  EXPECT_TRUE(monitor.OnLost(3, 101.5, "status liveliness lost").empty());
  EXPECT_TRUE(monitor.OnRunStarted(101.6).empty());
  ASSERT_TRUE(monitor.admitted());  // every robot was matched, and the plant stepped tick 0
  EXPECT_EQ(monitor.admitted_s(), 101.6);
  // Robot 3, in a flap at the admission, has the recovered grace (1 s) to speak.
  EXPECT_TRUE(monitor.OnAlive(3, 102.0).empty());
  EXPECT_TRUE(monitor.Tick(103.0).empty());
  EXPECT_EQ(monitor.plan().epoch(), 1u);
  EXPECT_EQ(Kinds(monitor.OnLost(3, 103.5, "status liveliness lost")),
            (std::vector<std::string>{"robot_lost", "rechained"}));
}

// A robot that dies after it was matched but before the convoy was admitted is lost a
// recovered grace after the admission (not at the end of the startup grace).
TEST(HealthMonitor, ARobotInAFlapAtTheAdmissionIsLostAfterTheRecoveredGrace) {
  HealthMonitor monitor = Chain(3);
  monitor.OnAlive(1, 100.5);
  monitor.OnAlive(2, 100.5);
  EXPECT_TRUE(monitor.OnLost(2, 100.8, "status liveliness lost").empty());
  monitor.OnAlive(3, 101.0);  // the last one matched: admitted, robot 2 awaited until 102.0
  ASSERT_TRUE(monitor.admitted());
  EXPECT_TRUE(monitor.Tick(101.9).empty());
  const HealthOutcome lost = monitor.Tick(102.0);
  const SupervisorEvent* event = FindEvent(lost, domain::EventKind::kRobotLost, 2);
  ASSERT_NE(event, nullptr);
  EXPECT_NE(event->detail.find("of the convoy's admission"), std::string::npos) << event->detail;
  EXPECT_EQ(monitor.plan().AssignmentOf(3).leader_id, 1);
}

// At the end of the startup grace the convoy is admitted as it is: a robot that flapped and is
// not alive then is lost (saying so), once.
TEST(HealthMonitor, StartupGraceLosesARobotNotAliveAfterItsFlaps) {
  HealthMonitor monitor = Chain(3);
  for (int id = 1; id <= 2; ++id) monitor.OnAlive(id, 100.5);
  monitor.OnLost(2, 101.0, "status liveliness lost");
  EXPECT_TRUE(monitor.Tick(100.0 + kGraceS - 0.01).empty());
  const HealthOutcome over = monitor.Tick(100.0 + kGraceS);
  EXPECT_TRUE(monitor.admitted());
  const SupervisorEvent* flapped = FindEvent(over, domain::EventKind::kRobotLost, 2);
  ASSERT_NE(flapped, nullptr);
  EXPECT_NE(flapped->detail.find("not alive at the end of the startup grace"), std::string::npos)
      << flapped->detail;
  EXPECT_NE(flapped->detail.find("1 times"), std::string::npos) << flapped->detail;
  const SupervisorEvent* silent = FindEvent(over, domain::EventKind::kRobotLost, 3);
  ASSERT_NE(silent, nullptr);
  EXPECT_NE(silent->detail.find("no status within the startup grace"), std::string::npos);
  EXPECT_EQ(monitor.health(2), RobotHealth::kLost);
  EXPECT_EQ(monitor.health(1), RobotHealth::kAlive);
}

// After the plant's finished status no robot is declared lost, neither by liveliness or
// deadline nor by the startup grace; a later run (OnRunResumed) is judged again.
TEST(HealthMonitor, NoVerdictBetweenTheRunsEndAndALaterRun) {
  HealthMonitor monitor = Chain(3);
  monitor.OnAlive(1, 100.5);
  monitor.OnAlive(2, 100.5);  // robot 3 never speaks: the startup grace would lose it
  EXPECT_FALSE(monitor.run_finished());
  EXPECT_TRUE(monitor.OnRunFinished(101.0).empty());
  EXPECT_TRUE(monitor.run_finished());
  EXPECT_TRUE(monitor.OnLost(2, 101.5, "status liveliness lost").empty());
  EXPECT_TRUE(monitor.Tick(100.0 + kGraceS + 5.0).empty());  // past the startup grace
  EXPECT_EQ(monitor.health(2), RobotHealth::kAlive);
  EXPECT_EQ(monitor.health(3), RobotHealth::kAwaited);
  EXPECT_EQ(monitor.plan().epoch(), 1u);
  EXPECT_TRUE(monitor.OnRunFinished(116.0).empty());  // idempotent

  EXPECT_TRUE(monitor.OnRunResumed(120.0).empty());
  EXPECT_FALSE(monitor.run_finished());
  const HealthOutcome grace = monitor.Tick(120.0);  // the grace's verdict, held back, is due
  EXPECT_NE(FindEvent(grace, domain::EventKind::kRobotLost, 3), nullptr);
  EXPECT_EQ(monitor.health(3), RobotHealth::kLost);
  EXPECT_EQ(Kinds(monitor.OnLost(2, 120.5, "status liveliness lost")),
            (std::vector<std::string>{"robot_lost", "rechained"}));
}

TEST(HealthMonitor, UnknownRobotCommandsAreRejected) {
  HealthMonitor monitor = Chain(3);
  for (const HealthOutcome& outcome :
       {monitor.Remove(42, 5), monitor.Reinsert(42, 6),
        monitor.SetFormation(42, control::FormationReference{}, 7)}) {
    EXPECT_TRUE(outcome.publish.empty());
    ASSERT_EQ(outcome.events.size(), 1u);
    EXPECT_EQ(outcome.events[0].kind, domain::EventKind::kCommandRejected);
    EXPECT_EQ(outcome.events[0].robot_id, 42);
    EXPECT_NE(outcome.events[0].detail.find("unknown robot"), std::string::npos);
    EXPECT_TRUE(DetailValue(outcome.events[0].detail, "request").has_value());
  }
  EXPECT_EQ(monitor.plan().epoch(), 1u);
  // Signs of life of unknown robots are ignored.
  EXPECT_TRUE(monitor.OnAlive(42, 101.0).empty());
  EXPECT_TRUE(monitor.OnLost(42, 101.0, "x").empty());
}

TEST(HealthMonitor, SetFormationValidatesAndRepublishes) {
  HealthMonitor monitor = Chain(3);
  control::FormationReference reference;
  reference.offset = control::Vec3(0.6, 0.5, 0.0);
  reference.amplitude = control::Vec3(0.1, 0.0, 0.0);
  const HealthOutcome accepted = monitor.SetFormation(3, reference, 11);
  EXPECT_EQ(accepted.publish, (std::vector<int>{3}));
  EXPECT_EQ(Kinds(accepted), (std::vector<std::string>{"command"}));  // no re-chaining
  EXPECT_EQ(monitor.plan().AssignmentOf(3).formation.offset[0], 0.6);
  EXPECT_EQ(monitor.plan().AssignmentOf(3).epoch, 2u);

  control::FormationReference zero = reference;
  zero.offset[0] = 0.0;
  zero.amplitude[0] = 0.0;
  control::FormationReference too_wide = reference;
  too_wide.amplitude[0] = -0.6;
  control::FormationReference nan = reference;
  nan.phase_rad[2] = std::numeric_limits<double>::quiet_NaN();
  for (const control::FormationReference& bad : {zero, too_wide, nan}) {
    const HealthOutcome rejected = monitor.SetFormation(3, bad, 12);
    ASSERT_EQ(rejected.events.size(), 1u);
    EXPECT_EQ(rejected.events[0].kind, domain::EventKind::kCommandRejected);
    EXPECT_TRUE(rejected.publish.empty());
  }
  EXPECT_EQ(monitor.plan().epoch(), 2u);
  EXPECT_EQ(monitor.plan().AssignmentOf(3).formation.offset[0], 0.6);
}

TEST(HealthMonitor, CommandDetailsRoundTrip) {
  const std::string accepted = CommandAcceptedDetail(123456789012345ull, "remove robot 3", 7, 2);
  EXPECT_EQ(accepted, "request=123456789012345 remove robot 3: epoch=7 changed=2");
  EXPECT_EQ(DetailValue(accepted, "request"), 123456789012345ull);
  EXPECT_EQ(DetailValue(accepted, "epoch"), 7u);
  EXPECT_EQ(DetailValue(accepted, "changed"), 2u);
  EXPECT_FALSE(DetailValue(accepted, "poch").has_value());
  EXPECT_FALSE(DetailValue("request= 5", "request").has_value());
}

}  // namespace
}  // namespace convoy::supervisor
