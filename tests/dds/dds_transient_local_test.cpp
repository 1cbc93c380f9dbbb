// Assignments are transient-local, keep-last 1 per robot: a reader created after they were
// published (a late or restarted agent) receives the latest assignment of every robot.
#include <gtest/gtest.h>

#include <chrono>

#include "dds_test_support.hpp"

namespace convoy::dds {
namespace {

using namespace std::chrono_literals;
using testing::TestDomainId;
using testing::TestParticipantConfig;
using testing::TestRobotId;
using testing::WaitUntil;

TEST(DdsTransientLocal, LateReaderReceivesLatestAssignmentOfEachRobot) {
  const uint32_t domain_id = TestDomainId();
  const RobotId robot_a = TestRobotId(1);
  const RobotId robot_b = TestRobotId(2);

  Participant supervisor(TestParticipantConfig(domain_id, "transient_local_supervisor"));
  Writer<msg::Assignment> writer(supervisor);
  ASSERT_TRUE(writer.Write(testing::MakeAssignment(robot_a, 1)));
  ASSERT_TRUE(writer.Write(testing::MakeAssignment(robot_a, 2)));  // a re-chain: epoch 2
  ASSERT_TRUE(writer.Write(testing::MakeAssignment(robot_b, 1)));
  ASSERT_EQ(writer.MatchedCount(), 0);  // published before any reader exists

  // The agent starts afterwards, in its own participant.
  Participant agent(TestParticipantConfig(domain_id, "transient_local_agent"));
  Reader<msg::Assignment> reader(agent);
  msg::Assignment got_a;
  msg::Assignment got_b;
  SampleMeta meta_a;
  ASSERT_TRUE(WaitUntil(
      [&] {
        return reader.TryGetLatest(robot_a, got_a, &meta_a) && reader.TryGetLatest(robot_b, got_b);
      },
      15s))
      << "late reader did not receive the stored assignments";
  EXPECT_EQ(got_a.epoch(), 2u);
  EXPECT_TRUE(got_a == testing::MakeAssignment(robot_a, 2));
  EXPECT_EQ(got_b.epoch(), 1u);
  EXPECT_TRUE(got_b == testing::MakeAssignment(robot_b, 1));
  // Keep-last 1 per robot: the superseded epoch 1 of robot_a was not replayed.
  EXPECT_EQ(meta_a.key_sample_count, 1u);
  EXPECT_EQ(reader.ReceivedCount(), 2u);
}

}  // namespace
}  // namespace convoy::dds
