// Assignments are transient-local, keep-last 1 per robot: a reader created after they were
// published (a late or restarted agent) receives the latest assignment of every robot. Wheel
// torques are transient-local for the recorder's reliable reader: a record reader created after
// an agent wrote torques receives all of them, in order; the plant's best-effort reader, created
// at the same time, matches the same writer and receives only what is written after it.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <vector>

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

TEST(DdsTransientLocal, LateRecordReaderReceivesEveryTorqueTheWriterHolds) {
  const uint32_t domain_id = TestDomainId();
  const RobotId robot = TestRobotId(3);
  constexpr int kWrittenBefore = 300;  // below kTorquesHistoryDepth: all of them are held
  static_assert(kWrittenBefore < kTorquesHistoryDepth);

  Participant agent(TestParticipantConfig(domain_id, "transient_local_torque_agent"));
  Writer<msg::WheelTorques> writer(agent, ForRobots({robot}));
  for (int tick = 0; tick < kWrittenBefore; ++tick) {
    ASSERT_TRUE(writer.Write(testing::MakeTorques(robot, static_cast<std::uint64_t>(tick))));
  }
  ASSERT_EQ(writer.MatchedCount(), 0);

  std::mutex mutex;
  std::vector<std::uint64_t> recorded;
  std::vector<std::uint64_t> controlled;
  const auto collect = [&](std::vector<std::uint64_t>& into) {
    Reader<msg::WheelTorques>::Options options;
    options.robot_ids = {robot};
    options.on_sample = [&mutex, &into](const msg::WheelTorques& sample, const SampleMeta&) {
      std::lock_guard lock(mutex);
      into.push_back(sample.tick());
    };
    return options;
  };
  Participant recorder(TestParticipantConfig(domain_id, "transient_local_torque_recorder"));
  Reader<msg::WheelTorques> record_reader(recorder, kTorquesTopic, kTorquesRecordReaderProfile,
                                          collect(recorded));
  Participant plant(TestParticipantConfig(domain_id, "transient_local_torque_plant"));
  Reader<msg::WheelTorques> control_reader(plant, collect(controlled));
  ASSERT_TRUE(writer.WaitForMatched(2, 15s)) << "the record and the control reader both match";
  ASSERT_TRUE(control_reader.WaitForMatched(1, 15s));
  // Written after both matched: the control reader gets these (best effort, so while its side of
  // the match settles it may miss some: one every 10 ms until it has one).
  std::uint64_t tick = kWrittenBefore;
  ASSERT_TRUE(WaitUntil(
      [&] {
        EXPECT_TRUE(writer.Write(testing::MakeTorques(robot, tick++)));
        std::lock_guard lock(mutex);
        return !controlled.empty();
      },
      10s));
  const std::uint64_t written = tick;
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::lock_guard lock(mutex);
        return recorded.size() >= written;
      },
      15s))
      << "the record reader got " << recorded.size() << " of " << written;
  std::lock_guard lock(mutex);
  ASSERT_EQ(recorded.size(), written);  // each once
  for (std::uint64_t k = 0; k < written; ++k) EXPECT_EQ(recorded[k], k) << "in order";
  // The control reader is volatile: nothing from before it matched.
  for (const std::uint64_t k : controlled) EXPECT_GE(k, static_cast<std::uint64_t>(kWrittenBefore));
}

}  // namespace
}  // namespace convoy::dds
