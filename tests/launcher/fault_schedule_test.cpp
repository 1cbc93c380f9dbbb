// The fault schedule: the scenario's faults as time-ordered actions; a stop expands into a stop
// and a continue; ties keep file order; Due() pops each action once.
#include "convoy/launcher/fault_schedule.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {
namespace {

using Kind = FaultAction::Kind;
using scenario::Fault;

Fault MakeFault(Fault::Kind kind, double at_s, int robot_id, double duration_s = 0.0) {
  Fault fault;
  fault.kind = kind;
  fault.at_s = at_s;
  fault.robot_id = robot_id;
  fault.duration_s = duration_s;
  return fault;
}

std::vector<Kind> Kinds(const std::vector<FaultAction>& actions) {
  std::vector<Kind> kinds;
  for (const FaultAction& action : actions) kinds.push_back(action.kind);
  return kinds;
}

TEST(FaultSchedule, OrdersByTimeAndExpandsAStopIntoStopAndContinue) {
  // In file order: a restart written before the kill it undoes, and a stop of 3 s at 10 s.
  const FaultSchedule schedule({MakeFault(Fault::Kind::kRestart, 40, 5),
                                MakeFault(Fault::Kind::kKill, 20, 5),
                                MakeFault(Fault::Kind::kStop, 10, 3, 3.0)});
  const std::vector<FaultAction>& actions = schedule.actions();
  ASSERT_EQ(actions.size(), 4u);
  EXPECT_EQ(Kinds(actions),
            (std::vector<Kind>{Kind::kStop, Kind::kContinue, Kind::kKill, Kind::kRestart}));
  EXPECT_DOUBLE_EQ(actions[0].at_s, 10.0);
  EXPECT_DOUBLE_EQ(actions[0].duration_s, 3.0);
  EXPECT_EQ(actions[0].robot_id, 3);
  // The continue: at the stop's end, tied to the stop's fault, reporting the stop's time.
  EXPECT_DOUBLE_EQ(actions[1].at_s, 13.0);
  EXPECT_DOUBLE_EQ(actions[1].fault_at_s, 10.0);
  EXPECT_EQ(actions[1].fault_index, 2u);
  EXPECT_EQ(actions[1].robot_id, 3);
  EXPECT_DOUBLE_EQ(actions[2].at_s, 20.0);
  EXPECT_EQ(actions[2].fault_index, 1u);
  EXPECT_DOUBLE_EQ(actions[3].at_s, 40.0);
  EXPECT_EQ(actions[3].fault_index, 0u);
  EXPECT_TRUE(actions[0].TakesRobotOut());
  EXPECT_FALSE(actions[1].TakesRobotOut());
  EXPECT_TRUE(actions[2].TakesRobotOut());
  EXPECT_FALSE(actions[3].TakesRobotOut());
}

// A lockstep plant holds once at each time an agent or supervisor action is due.
TEST(FaultSchedule, SimTimesAreEachDueTimeOnce) {
  const FaultSchedule schedule(
      {MakeFault(Fault::Kind::kRestart, 40, 5), MakeFault(Fault::Kind::kKill, 20, 5),
       MakeFault(Fault::Kind::kKill, 20, 7), MakeFault(Fault::Kind::kStop, 10, 3, 3.0)});
  EXPECT_EQ(schedule.SimTimes(), (std::vector<double>{10.0, 13.0, 20.0, 40.0}));
  EXPECT_TRUE(FaultSchedule({}).SimTimes().empty());
}

TEST(FaultSchedule, TiesKeepFileOrder) {
  // Three faults at 20 s and a stop ending at 20 s (its continue counts as written after it).
  const FaultSchedule schedule(
      {MakeFault(Fault::Kind::kKill, 20, 4), MakeFault(Fault::Kind::kStop, 15, 2, 5.0),
       MakeFault(Fault::Kind::kRestart, 20, 7), MakeFault(Fault::Kind::kKill, 20, 1)});
  const std::vector<FaultAction>& actions = schedule.actions();
  ASSERT_EQ(actions.size(), 5u);
  EXPECT_EQ(Kinds(actions), (std::vector<Kind>{Kind::kStop, Kind::kKill, Kind::kContinue,
                                               Kind::kRestart, Kind::kKill}));
  std::vector<int> robots;
  for (const FaultAction& action : actions) robots.push_back(action.robot_id);
  EXPECT_EQ(robots, (std::vector<int>{2, 4, 2, 7, 1}));
}

TEST(FaultSchedule, DuePopsWhatIsDueOnce) {
  FaultSchedule schedule({MakeFault(Fault::Kind::kKill, 20, 5),
                          MakeFault(Fault::Kind::kRestart, 40, 5),
                          MakeFault(Fault::Kind::kStop, 20, 6, 0.5)});
  EXPECT_TRUE(schedule.Due(19.99).empty());
  const std::vector<FaultAction> at_20 = schedule.Due(20.0);  // at_s <= t is due
  EXPECT_EQ(Kinds(at_20), (std::vector<Kind>{Kind::kKill, Kind::kStop}));
  EXPECT_TRUE(schedule.Due(20.0).empty());
  // A late poll gets everything it passed, in order.
  EXPECT_EQ(Kinds(schedule.Due(45.0)), (std::vector<Kind>{Kind::kContinue, Kind::kRestart}));
  EXPECT_TRUE(schedule.done());
  EXPECT_TRUE(schedule.Due(1e9).empty());
}

TEST(FaultSchedule, NoFaultsIsAnEmptySchedule) {
  FaultSchedule schedule({});
  EXPECT_TRUE(schedule.done());
  EXPECT_TRUE(schedule.Due(1e9).empty());
}

}  // namespace
}  // namespace convoy::launcher

namespace convoy::launcher {
namespace {

// Network faults are due on the wall clock since tick 0, process faults on sim time: in a
// lockstep run far ahead of (or behind) real time, each must wait for its own clock.
TEST(FaultSchedule, NetworkFaultsFollowTheWallClockAndPairTheirEnds) {
  scenario::Fault partition;
  partition.kind = scenario::Fault::Kind::kPartition;
  partition.at_s = 20;
  partition.duration_s = 5;
  partition.hosts = {"r5"};
  scenario::Fault loss;
  loss.kind = scenario::Fault::Kind::kPacketLoss;
  loss.at_s = 10;
  loss.loss_percent = 30;  // duration 0: to the end, so no end action
  scenario::Fault down;
  down.kind = scenario::Fault::Kind::kHostDown;
  down.at_s = 30;
  down.hosts = {"r7"};
  down.restart_at_s = 40;
  scenario::Fault stall;
  stall.kind = scenario::Fault::Kind::kStopSupervisor;
  stall.at_s = 15;
  stall.duration_s = 3;
  FaultSchedule schedule({partition, loss, down, stall});
  using Kind = FaultAction::Kind;
  EXPECT_EQ(schedule.actions().size(), 7u);
  EXPECT_EQ(schedule.SimTimes(), (std::vector<double>{15.0, 18.0}))
      << "a lockstep plant holds only at the supervisor's stop and continue";
  // Sim time far ahead, wall clock not started: only the supervisor's stop and continue.
  std::vector<FaultAction> due = schedule.Due(100.0, -1.0);
  ASSERT_EQ(due.size(), 2u);
  EXPECT_EQ(due[0].kind, Kind::kStopSupervisor);
  EXPECT_EQ(due[1].kind, Kind::kContinueSupervisor);
  EXPECT_DOUBLE_EQ(due[1].at_s, 18.0);
  EXPECT_TRUE(schedule.Due(100.0, 9.9).empty());
  due = schedule.Due(100.0, 25.0);
  ASSERT_EQ(due.size(), 3u);
  EXPECT_EQ(due[0].kind, Kind::kLoss);
  EXPECT_DOUBLE_EQ(due[0].loss_percent, 30.0);
  EXPECT_TRUE(due[0].hosts.empty());
  EXPECT_EQ(due[1].kind, Kind::kPartition);
  EXPECT_EQ(due[1].hosts, std::vector<std::string>{"r5"});
  EXPECT_EQ(due[2].kind, Kind::kHeal);
  EXPECT_DOUBLE_EQ(due[2].fault_at_s, 20.0);
  EXPECT_FALSE(schedule.done());
  due = schedule.Due(0.0, 41.0);
  ASSERT_EQ(due.size(), 2u);
  EXPECT_EQ(due[0].kind, Kind::kHostDown);
  EXPECT_EQ(due[1].kind, Kind::kHostUp);
  EXPECT_DOUBLE_EQ(due[1].at_s, 40.0);
  EXPECT_TRUE(schedule.done());
  for (const FaultAction& action : schedule.actions()) {
    EXPECT_FALSE(action.IsAgentAction());
    EXPECT_FALSE(action.TakesRobotOut());
  }
}

}  // namespace
}  // namespace convoy::launcher
