// Per-robot partitions (topics.hpp): a robot's torques and status are accepted only from a writer
// in that robot's partition. With DDS Security the permissions decide who may write in which
// partition (tests/security); these tests prove the readers' side without security: a writer
// in robot B's partition cannot pass off robot A's samples, neither to per-robot readers
// (Options::robot_ids) nor to the all-robots reader (which checks the writer's partition), and
// its flood of forged samples does not displace robot A's genuine ones.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>

#include "dds_test_support.hpp"

namespace convoy::dds {
namespace {

using namespace std::chrono_literals;
using testing::MakeStatus;
using testing::MakeTorques;
using testing::TestDomainId;
using testing::TestParticipantConfig;
using testing::TestRobotId;
using testing::WaitUntil;

class DdsPartition : public ::testing::Test {
 protected:
  DdsPartition()
      : domain_id_(TestDomainId()),
        robot_a_(TestRobotId(1)),
        robot_b_(TestRobotId(2)),
        agent_a_(TestParticipantConfig(domain_id_, "partition_agent_a")),
        agent_b_(TestParticipantConfig(domain_id_, "partition_agent_b")),
        plant_(TestParticipantConfig(domain_id_, "partition_plant")) {}

  uint32_t domain_id_;
  RobotId robot_a_, robot_b_;
  Participant agent_a_, agent_b_, plant_;
};

// Writes A's genuine sample (tick 1) and B's forged sample for A (tick 999) until the reader
// holds A's genuine sample, then forged ones until the reader has refused 100; returns what
// the reader holds for A.
template <typename T, typename Make>
T ForgeWhileGenuineFlows(Writer<T>& genuine, Writer<T>& forger, Reader<T>& reader, RobotId a,
                         Make make) {
  EXPECT_TRUE(reader.WaitForMatched(2, 10s));
  const T real = make(a, 1);
  const T forged = make(a, 999);
  T held;
  EXPECT_TRUE(WaitUntil(
      [&] {
        for (int i = 0; i < 20; ++i) EXPECT_TRUE(forger.Write(forged));
        EXPECT_TRUE(genuine.Write(real));
        return WaitUntil([&] { return reader.TryGetLatest(a, held) && held == real; }, 20ms);
      },
      10s));
  // The flood goes on until the reader has refused 100 forged samples. The torques are best
  // effort, so a burst written faster than the reader takes it loses samples on the way; the
  // count, not the number written, proves that the forgeries reached the reader.
  EXPECT_TRUE(WaitUntil(
      [&] {
        for (int i = 0; i < 20; ++i) EXPECT_TRUE(forger.Write(forged));
        return reader.RefusedForeignRobotCount() >= 100;
      },
      10s));
  EXPECT_TRUE(reader.TryGetLatest(a, held));
  return held;
}

TEST_F(DdsPartition, PerRobotReadersTakeARobotsTorquesOnlyFromItsPartition) {
  Writer<msg::WheelTorques> genuine(agent_a_, ForRobots({robot_a_}));
  Writer<msg::WheelTorques> forger(agent_b_, ForRobots({robot_b_}));  // B writes "A"'s torques
  Reader<msg::WheelTorques>::Options options;
  options.robot_ids = {robot_a_, robot_b_};
  Reader<msg::WheelTorques> reader(plant_, options);
  const msg::WheelTorques held =
      ForgeWhileGenuineFlows(genuine, forger, reader, robot_a_, MakeTorques);
  EXPECT_EQ(held.tick(), 1u) << "a forged sample got into robot A's mailbox";
  EXPECT_FALSE(reader.Latest(robot_b_)) << "robot B never wrote its own torques";
}

TEST_F(DdsPartition, TheAllRobotsReaderChecksTheWritersPartition) {
  Writer<msg::AgentStatus> genuine(agent_a_, ForRobots({robot_a_}));
  Writer<msg::AgentStatus> forger(agent_b_, ForRobots({robot_b_}));
  Reader<msg::AgentStatus> reader(plant_);  // no robot_ids: every robot's partition
  const msg::AgentStatus held =
      ForgeWhileGenuineFlows(genuine, forger, reader, robot_a_, MakeStatus);
  EXPECT_EQ(held.tick(), 1u) << "a forged sample got into robot A's mailbox";
}

TEST_F(DdsPartition, AWriterForSeveralRobotsIsInEachOfTheirPartitions) {
  Writer<msg::WheelTorques> both(agent_a_, ForRobots({robot_a_, robot_b_}));
  Reader<msg::WheelTorques>::Options options;
  options.robot_ids = {robot_a_, robot_b_};
  Reader<msg::WheelTorques> reader(plant_, options);
  ASSERT_TRUE(reader.WaitForMatched(2, 10s)) << "one writer, matched by both robots' readers";
  EXPECT_TRUE(WaitUntil(
      [&] {
        EXPECT_TRUE(both.Write(MakeTorques(robot_a_, 3)));
        EXPECT_TRUE(both.Write(MakeTorques(robot_b_, 4)));
        return reader.Latest(robot_a_) && reader.Latest(robot_b_);
      },
      10s));
  // Each robot's reader gets the writer's samples of both robots (a partition is the writer's,
  // not the sample's) and keeps its own robot's.
  EXPECT_EQ(reader.Latest(robot_a_)->tick(), 3u);
  EXPECT_EQ(reader.Latest(robot_b_)->tick(), 4u);
}

TEST_F(DdsPartition, PerRobotStreamsNeedTheirRobots) {
  EXPECT_THROW(Writer<msg::WheelTorques>{agent_a_}, std::runtime_error);
  EXPECT_THROW(Writer<msg::Pose>(agent_a_, ForRobots({robot_a_})), std::runtime_error);
  Reader<msg::Pose>::Options pose_options;
  pose_options.robot_ids = {robot_a_};
  EXPECT_THROW(Reader<msg::Pose>(plant_, pose_options), std::runtime_error);
}

}  // namespace
}  // namespace convoy::dds
