// AssignmentResender: when the supervisor writes a robot's assignment again, without DDS and
// with the clock passed in. Agents send a status every 100 ms or more often; the tests send one
// every 125 ms, on times exact in binary (from 64 s), so that "0.5 s later" is exactly that.
#include "convoy/supervisor/assignment_resender.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "chain_robots.hpp"
#include "convoy/supervisor/formation_plan.hpp"

namespace convoy::supervisor {
namespace {

using domain::AgentMode;

constexpr double kT0 = 64.0;  // the supervisor's monotonic clock at the first write
constexpr double kStatusPeriodS = 0.125;

// The status times in [from_s, to_s): from_s, from_s + 125 ms, ...
std::vector<double> StatusTimes(double from_s, double to_s) {
  std::vector<double> times;
  for (int k = 0; from_s + k * kStatusPeriodS < to_s; ++k)
    times.push_back(from_s + k * kStatusPeriodS);
  return times;
}

std::vector<int> Ids(const std::vector<Resend>& due) {
  std::vector<int> ids;
  for (const Resend& resend : due) ids.push_back(resend.robot_id);
  return ids;
}

// Statuses of `robot_id` every 125 ms over [from_s, to_s), with Due asked after each, as the
// supervisor's loop does; returns every re-send due meanwhile.
std::vector<Resend> Statuses(AssignmentResender& resender, int robot_id, AgentMode mode,
                             std::uint32_t epoch, double from_s, double to_s) {
  std::vector<Resend> all;
  for (const double t : StatusTimes(from_s, to_s)) {
    resender.OnStatus(robot_id, mode, epoch, t);
    for (const Resend& resend : resender.Due(t)) all.push_back(resend);
  }
  return all;
}

TEST(AssignmentResender, ConfigIsValidated) {
  EXPECT_NO_THROW(ResendConfig{}.Validate());
  for (const double bad : {0.0, -0.5, std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()}) {
    try {
      AssignmentResender resender(ResendConfig{.grace_s = bad});
      ADD_FAILURE() << "grace_s " << bad << " accepted";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find("resend: grace_s: expected"), std::string::npos)
          << error.what();
    }
    EXPECT_THROW(AssignmentResender(ResendConfig{.interval_s = bad}), std::invalid_argument);
  }
}

// (1) A robot reporting waiting_assignment past the grace gets its assignment again, once per
// interval: never before the grace, exactly once in each interval after it.
TEST(AssignmentResender, WaitingRobotGetsItsAssignmentAgainOncePerInterval) {
  AssignmentResender resender;  // grace 0.5 s, interval 0.5 s
  resender.OnPublished(5, 3);
  EXPECT_TRUE(Statuses(resender, 5, AgentMode::kWaitingAssignment, 0, kT0, kT0 + 0.5).empty())
      << "within the grace";
  const std::vector<Resend> first =
      Statuses(resender, 5, AgentMode::kWaitingAssignment, 0, kT0 + 0.5, kT0 + 0.6);
  ASSERT_EQ(Ids(first), (std::vector<int>{5}));
  EXPECT_EQ(first[0].epoch, 3u) << "the epoch last written, not a new one";
  EXPECT_EQ(first[0].reported_mode, AgentMode::kWaitingAssignment);
  EXPECT_EQ(first[0].reported_epoch, 0u);
  EXPECT_EQ(first[0].behind_for_s, 0.5);
  EXPECT_EQ(first[0].count, 1);
  EXPECT_EQ(first[0].Describe(),
            "epoch=3 again: status waiting_assignment (epoch 0) for 0.50 s, re-send 1");

  // Still waiting: one more at each interval, not at every status (Due is asked 4 times per
  // interval here, and once more at the same instant).
  EXPECT_TRUE(resender.Due(kT0 + 0.5).empty());
  const std::vector<Resend> later =
      Statuses(resender, 5, AgentMode::kWaitingAssignment, 0, kT0 + 0.625, kT0 + 2.1);
  ASSERT_EQ(Ids(later), (std::vector<int>{5, 5, 5}));  // at 1.0, 1.5 and 2.0 s
  EXPECT_EQ(later[0].count, 2);
  EXPECT_EQ(later[2].count, 4);
  for (const Resend& resend : later) EXPECT_EQ(resend.epoch, 3u);

  // The assignment arrived: nothing more, and the count starts over on a later lag.
  EXPECT_TRUE(Statuses(resender, 5, AgentMode::kRunning, 3, kT0 + 2.125, kT0 + 4.0).empty());
  const std::vector<Resend> again =
      Statuses(resender, 5, AgentMode::kWaitingAssignment, 0, kT0 + 4.0, kT0 + 4.6);
  ASSERT_EQ(Ids(again), (std::vector<int>{5}));
  EXPECT_EQ(again[0].count, 1);
}

// (2) A robot that reports the epoch last written for it gets nothing, whatever its mode (a
// safe stop is the agent's business, not a lost assignment); so does one ahead of it (another
// supervisor's newer write).
TEST(AssignmentResender, RobotReportingTheCurrentEpochGetsNothing) {
  AssignmentResender resender;
  resender.OnPublished(2, 1);
  resender.OnPublished(3, 4);
  resender.OnPublished(4, 4);
  for (const double t : StatusTimes(kT0, kT0 + 5.0)) {
    resender.OnStatus(2, AgentMode::kRunning, 1, t);
    resender.OnStatus(3, AgentMode::kSafeStop, 4, t);
    resender.OnStatus(4, AgentMode::kRunning, 5, t);
    EXPECT_TRUE(resender.Due(t).empty()) << "t = " << t;
  }
}

// Only what the robot was written counts: after a re-chain that published robots 5 and 6 at
// epoch 2, robot 3 (still written at epoch 1) reporting epoch 1 is up to date.
TEST(AssignmentResender, ComparesWithTheEpochWrittenForThatRobotNotThePlans) {
  FormationPlan plan(testing::ChainRobots(10), control::Circle{});
  AssignmentResender resender;
  for (int id : plan.robot_ids()) resender.OnPublished(id, plan.AssignmentOf(id).epoch);
  for (const AssignmentChange& change : plan.MarkLost(5)) {
    resender.OnPublished(change.robot_id, plan.AssignmentOf(change.robot_id).epoch);
  }
  ASSERT_EQ(plan.epoch(), 2u);
  EXPECT_EQ(resender.published_epoch(3), 1u);
  EXPECT_EQ(resender.published_epoch(6), 2u);
  std::vector<Resend> due;
  for (const double t : StatusTimes(kT0, kT0 + 2.0)) {
    for (int id : plan.robot_ids()) {
      const std::uint32_t in_force = id == 6 ? 1 : *resender.published_epoch(id);  // 6 lags
      resender.OnStatus(id, AgentMode::kRunning, in_force, t);
    }
    for (const Resend& resend : resender.Due(t)) due.push_back(resend);
  }
  ASSERT_FALSE(due.empty());
  for (const Resend& resend : due) {
    EXPECT_EQ(resend.robot_id, 6);
    EXPECT_EQ(resend.epoch, 2u);
  }
}

// (3) A robot running on an older epoch than the one last written for it, past the grace, gets
// it again; one that catches up within the grace does not.
TEST(AssignmentResender, RobotOnAnOlderEpochPastTheGraceGetsItAgain) {
  AssignmentResender resender;
  resender.OnPublished(6, 1);
  resender.OnPublished(7, 1);
  EXPECT_TRUE(Statuses(resender, 6, AgentMode::kRunning, 1, kT0, kT0 + 1.0).empty());
  resender.OnPublished(6, 2);  // re-chained: 6 follows 4
  resender.OnPublished(7, 2);
  // Robot 7 catches up after 0.3 s (a normal delivery); robot 6 stays on epoch 1.
  std::vector<Resend> due;
  for (const double t : StatusTimes(kT0 + 1.0, kT0 + 2.1)) {
    resender.OnStatus(6, AgentMode::kRunning, 1, t);
    resender.OnStatus(7, AgentMode::kRunning, t < kT0 + 1.3 ? 1 : 2, t);
    for (const Resend& resend : resender.Due(t)) due.push_back(resend);
  }
  ASSERT_EQ(Ids(due), (std::vector<int>{6, 6}));  // at 1.5 and 2.0 s
  EXPECT_EQ(due[0].epoch, 2u);
  EXPECT_EQ(due[0].reported_mode, AgentMode::kRunning);
  EXPECT_EQ(due[0].reported_epoch, 1u);
  EXPECT_EQ(due[0].Describe(), "epoch=2 again: status running (epoch 1) for 0.50 s, re-send 1");
}

// A status that crossed a new write is no lag: the grace starts over with every write.
TEST(AssignmentResender, EveryWriteStartsTheGraceOver) {
  AssignmentResender resender;
  resender.OnPublished(5, 2);
  EXPECT_TRUE(Statuses(resender, 5, AgentMode::kRunning, 1, kT0, kT0 + 0.5).empty());
  resender.OnPublished(5, 3);  // a newer write just as the grace would have ended
  EXPECT_TRUE(Statuses(resender, 5, AgentMode::kRunning, 1, kT0 + 0.5, kT0 + 1.0).empty());
  EXPECT_EQ(Ids(Statuses(resender, 5, AgentMode::kRunning, 1, kT0 + 1.0, kT0 + 1.1)),
            (std::vector<int>{5}));
}

// (4) Lost and out robots: a dead agent gets nothing (its last status is no lag); a restarted
// one, alive and waiting while still out of the formation, gets its `out` assignment again.
TEST(AssignmentResender, LostRobotAliveAndWaitingGetsItsOutAssignmentAgain) {
  AssignmentResender resender;
  resender.OnPublished(5, 1);
  EXPECT_TRUE(Statuses(resender, 5, AgentMode::kRunning, 1, kT0, kT0 + 1.0).empty());
  // Agent 5 is killed: the supervisor marks it lost and writes its `out` at epoch 2. Its last
  // status (epoch 1) came just before; then it is silent.
  resender.OnPublished(5, 2);
  resender.OnStatus(5, AgentMode::kRunning, 1, kT0 + 1.0);
  resender.OnSilent(5);  // status liveliness lost
  for (const double t : StatusTimes(kT0 + 1.125, kT0 + 10.0)) {
    EXPECT_TRUE(resender.Due(t).empty()) << "a dead agent, t = " << t;
  }
  // Restarted (lost still, e.g. within a rejoin hold): it waits, the `out` at epoch 2 is due.
  const std::vector<Resend> due =
      Statuses(resender, 5, AgentMode::kWaitingAssignment, 0, kT0 + 10.0, kT0 + 10.6);
  ASSERT_EQ(Ids(due), (std::vector<int>{5}));
  EXPECT_EQ(due[0].epoch, 2u);
  // It takes the `out` (an out agent runs its brake): nothing more.
  EXPECT_TRUE(Statuses(resender, 5, AgentMode::kRunning, 2, kT0 + 10.625, kT0 + 12.0).empty());
  // A silence within the grace cancels a lag under way.
  resender.OnPublished(5, 3);
  EXPECT_TRUE(Statuses(resender, 5, AgentMode::kRunning, 2, kT0 + 12.0, kT0 + 12.5).empty());
  resender.OnSilent(5);
  EXPECT_TRUE(resender.Due(kT0 + 13.0).empty());
}

// Nothing is re-sent that was never written (a recovering or standby supervisor), nor after a
// step down (Clear); robots are judged independently, in robot id order.
TEST(AssignmentResender, NothingWrittenNothingResentAndRobotsAreIndependent) {
  AssignmentResender resender;
  EXPECT_TRUE(Statuses(resender, 1, AgentMode::kWaitingAssignment, 0, kT0, kT0 + 2.0).empty());
  EXPECT_FALSE(resender.published_epoch(1).has_value());
  resender.OnPublished(9, 1);
  resender.OnPublished(2, 1);
  std::vector<Resend> due;
  for (const double t : StatusTimes(kT0, kT0 + 0.6)) {
    resender.OnStatus(9, AgentMode::kWaitingAssignment, 0, t);
    resender.OnStatus(2, AgentMode::kWaitingAssignment, 0, t);
    for (const Resend& resend : resender.Due(t)) due.push_back(resend);
  }
  EXPECT_EQ(Ids(due), (std::vector<int>{2, 9}));
  resender.Clear();
  EXPECT_TRUE(
      Statuses(resender, 2, AgentMode::kWaitingAssignment, 0, kT0 + 1.0, kT0 + 3.0).empty());
}

// The grace and the interval are the configured ones.
TEST(AssignmentResender, UsesTheConfiguredGraceAndInterval) {
  AssignmentResender resender(ResendConfig{.grace_s = 1.0, .interval_s = 2.0});
  resender.OnPublished(4, 7);
  std::vector<double> at_s;
  for (const double t : StatusTimes(kT0, kT0 + 5.1)) {
    resender.OnStatus(4, AgentMode::kWaitingAssignment, 0, t);
    if (!resender.Due(t).empty()) at_s.push_back(t - kT0);
  }
  EXPECT_EQ(at_s, (std::vector<double>{1.0, 3.0, 5.0}));
}

}  // namespace
}  // namespace convoy::supervisor
