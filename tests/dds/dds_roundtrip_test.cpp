// Every convoy message type crosses from one participant to another with all its fields
// intact; the mailbox keeps the latest sample per robot; content filters select robots.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <vector>

#include "dds_test_support.hpp"

namespace convoy::dds {
namespace {

using namespace std::chrono_literals;
using testing::TestDomainId;
using testing::TestParticipantConfig;
using testing::TestRobotId;
using testing::WaitUntil;

class DdsRoundTrip : public ::testing::Test {
 protected:
  DdsRoundTrip()
      : domain_id_(TestDomainId()),
        sender_(TestParticipantConfig(domain_id_, "roundtrip_sender")),
        receiver_(TestParticipantConfig(domain_id_, "roundtrip_receiver")) {}

  // Publishes `sample` (again every 50 ms: best-effort samples sent while the reader's side
  // of the match is still settling may be lost) until the reader's mailbox holds it.
  template <typename T>
  T SendUntilReceived(const T& sample, Writer<T>& writer, Reader<T>& reader) {
    EXPECT_TRUE(writer.WaitForMatched(1, 10s)) << writer.topic_name();
    EXPECT_TRUE(reader.WaitForMatched(1, 10s)) << reader.topic_name();
    const RobotId key = TopicTraits<T>::KeyOf(sample);
    T received;
    const bool arrived = WaitUntil(
        [&] {
          EXPECT_TRUE(writer.Write(sample));
          return WaitUntil([&] { return reader.TryGetLatest(key, received); }, 50ms);
        },
        10s);
    EXPECT_TRUE(arrived) << writer.topic_name();
    return received;
  }

  uint32_t domain_id_;
  Participant sender_;
  Participant receiver_;
};

TEST_F(DdsRoundTrip, PoseArrivesWithAllFields) {
  Writer<msg::Pose> writer(sender_);
  Reader<msg::Pose> reader(receiver_);
  const msg::Pose sent = testing::MakePose(TestRobotId(1), 42);
  const msg::Pose received = SendUntilReceived(sent, writer, reader);
  EXPECT_EQ(received.robot_id(), sent.robot_id());
  EXPECT_EQ(received.tick(), 42u);
  EXPECT_EQ(received.stamp_ns(), sent.stamp_ns());
  EXPECT_EQ(received.x_m(), sent.x_m());
  EXPECT_EQ(received.y_m(), sent.y_m());
  EXPECT_EQ(received.theta_rad(), sent.theta_rad());
  EXPECT_EQ(received.valid(), true);
  EXPECT_TRUE(received == sent);  // and nothing else differs (generated operator==)
}

TEST_F(DdsRoundTrip, WheelTorquesArriveWithAllFields) {
  Writer<msg::WheelTorques> writer(sender_, ForRobots({TestRobotId(2)}));
  Reader<msg::WheelTorques> reader(receiver_);
  const msg::WheelTorques sent = testing::MakeTorques(TestRobotId(2), 43);
  const msg::WheelTorques received = SendUntilReceived(sent, writer, reader);
  EXPECT_EQ(received.robot_id(), sent.robot_id());
  EXPECT_EQ(received.tick(), 43u);
  EXPECT_EQ(received.tau1_nm(), sent.tau1_nm());
  EXPECT_EQ(received.tau2_nm(), sent.tau2_nm());
  EXPECT_EQ(received.tau3_nm(), sent.tau3_nm());
  EXPECT_TRUE(received == sent);
}

TEST_F(DdsRoundTrip, RunEventAndPlantStatusArriveWithAllFields) {
  {
    Writer<msg::RunEvent> writer(sender_);
    Reader<msg::RunEvent> reader(receiver_);
    msg::RunEvent sent;
    sent.stamp_ns(20'000'000'000);
    sent.kind("rechained");
    sent.robot_id(TestRobotId(6));
    sent.detail("follower of 5 -> follower of 4");
    const msg::RunEvent received = SendUntilReceived(sent, writer, reader);
    EXPECT_TRUE(received == sent);
  }
  Writer<msg::PlantStatus> writer(sender_);
  Reader<msg::PlantStatus> reader(receiver_);
  msg::PlantStatus sent;
  sent.tick(1234);
  sent.stamp_ns(12'340'000'000);
  sent.duration_s(60.0);
  sent.real_time_factor(3.5);
  sent.deadline_misses(2);
  sent.finished(true);
  const msg::PlantStatus received = SendUntilReceived(sent, writer, reader);
  EXPECT_TRUE(received == sent);
}

TEST_F(DdsRoundTrip, AssignmentArrivesWithAllFields) {
  Writer<msg::Assignment> writer(sender_);
  Reader<msg::Assignment> reader(receiver_);
  const msg::Assignment sent = testing::MakeAssignment(TestRobotId(3), 5);
  const msg::Assignment received = SendUntilReceived(sent, writer, reader);
  EXPECT_EQ(received.robot_id(), sent.robot_id());
  EXPECT_EQ(received.epoch(), 5u);
  EXPECT_EQ(received.role(), msg::ROLE_FOLLOWER);
  EXPECT_EQ(received.leader_id(), sent.leader_id());
  EXPECT_EQ(received.time_origin_ns(), sent.time_origin_ns());
  EXPECT_TRUE(received.formation() == sent.formation());
  EXPECT_EQ(received.formation().phase_theta_rad(), sent.formation().phase_theta_rad());
  EXPECT_EQ(received.trajectory().kind(), msg::TRAJECTORY_WAYPOINTS);
  EXPECT_TRUE(received.trajectory().lissajous() == sent.trajectory().lissajous());
  EXPECT_TRUE(received.trajectory().circle() == sent.trajectory().circle());
  EXPECT_TRUE(received.trajectory().line() == sent.trajectory().line());
  ASSERT_EQ(received.trajectory().waypoints().size(), 3u);
  EXPECT_EQ(received.trajectory().waypoints()[2].t_s(), 4.0);
  EXPECT_EQ(received.trajectory().waypoints()[2].theta_rad(), 0.2);
  EXPECT_TRUE(received == sent);
}

TEST_F(DdsRoundTrip, AgentStatusArrivesWithAllFields) {
  Writer<msg::AgentStatus> writer(sender_, ForRobots({TestRobotId(4)}));
  Reader<msg::AgentStatus> reader(receiver_);
  const msg::AgentStatus sent = testing::MakeStatus(TestRobotId(4), 44);
  const msg::AgentStatus received = SendUntilReceived(sent, writer, reader);
  EXPECT_EQ(received.mode(), msg::MODE_SAFE_STOP);
  EXPECT_EQ(received.step_status(), msg::STEP_DEGENERATE_GEOMETRY);
  EXPECT_EQ(received.z_hat(), sent.z_hat());
  EXPECT_EQ(received.rejected_stale_count(), 4u);
  EXPECT_TRUE(received == sent);
}

TEST_F(DdsRoundTrip, CommandArrivesWithAllFields) {
  Writer<msg::Command> writer(sender_);
  Reader<msg::Command> reader(receiver_);
  const msg::Command sent = testing::MakeCommand(TestRobotId(5), 99);
  const msg::Command received = SendUntilReceived(sent, writer, reader);
  EXPECT_EQ(received.kind(), msg::COMMAND_SET_FORMATION);
  EXPECT_EQ(received.request_id(), 99u);
  EXPECT_TRUE(received == sent);
}

TEST_F(DdsRoundTrip, MailboxKeepsLatestPerRobotAndCallbackSeesEverySample) {
  std::atomic<int> callback_count = 0;
  Reader<msg::Pose>::Options options;
  options.on_sample = [&](const msg::Pose&, const SampleMeta&) { ++callback_count; };
  Writer<msg::Pose> writer(sender_);
  Reader<msg::Pose> reader(receiver_, options);
  const RobotId robot_a = TestRobotId(1);
  const RobotId robot_b = TestRobotId(2);
  SendUntilReceived(testing::MakePose(robot_a, 1), writer, reader);

  for (uint64_t tick = 2; tick <= 20; ++tick) {
    ASSERT_TRUE(writer.Write(testing::MakePose(robot_a, tick)));
    ASSERT_TRUE(writer.Write(testing::MakePose(robot_b, 1000 + tick)));
  }
  msg::Pose latest_a;
  msg::Pose latest_b;
  SampleMeta meta_b;
  ASSERT_TRUE(WaitUntil(
      [&] {
        return reader.TryGetLatest(robot_a, latest_a) && latest_a.tick() == 20 &&
               reader.TryGetLatest(robot_b, latest_b, &meta_b) && latest_b.tick() == 1020;
      },
      5s));
  EXPECT_EQ(latest_b.robot_id(), robot_b);
  EXPECT_GE(meta_b.key_sample_count, 1u);
  EXPECT_TRUE(meta_b.publication_handle == writer.handle());
  EXPECT_GT(meta_b.source_timestamp_ns, 0);
  EXPECT_GE(callback_count.load(), 2);
  // The callback runs right after the mailbox update, on the DDS thread.
  EXPECT_TRUE(WaitUntil(
      [&] { return static_cast<uint64_t>(callback_count.load()) == reader.ReceivedCount(); }, 1s));
  EXPECT_FALSE(reader.Latest(TestRobotId(9)).has_value());
}

// Fast DDS keeps at most 10 instances per endpoint by default; the profiles lift that limit.
TEST_F(DdsRoundTrip, FiftyRobotsShareOneTopicBeyondTheDefaultInstanceLimit) {
  constexpr int kRobotCount = 50;
  Writer<msg::Pose> writer(sender_);
  Reader<msg::Pose> reader(receiver_);
  SendUntilReceived(testing::MakePose(TestRobotId(0), 1), writer, reader);
  ASSERT_TRUE(WaitUntil(
      [&] {
        for (int i = 0; i < kRobotCount; ++i) {
          EXPECT_TRUE(writer.Write(testing::MakePose(TestRobotId(i), 2)));
        }
        return WaitUntil([&] { return reader.Keys().size() == kRobotCount; }, 100ms);
      },
      5s))
      << "robots seen: " << reader.Keys().size();
  for (int i = 0; i < kRobotCount; ++i) {
    ASSERT_TRUE(reader.Latest(TestRobotId(i)).has_value()) << i;
  }
}

TEST_F(DdsRoundTrip, RobotIdFilterDeliversOnlySelectedRobots) {
  const RobotId own = TestRobotId(1);
  const RobotId leader = TestRobotId(2);
  const RobotId other = TestRobotId(3);
  Reader<msg::Pose>::Options options;
  options.only_robot_ids = {own, leader};
  Writer<msg::Pose> writer(sender_);
  Reader<msg::Pose> reader(receiver_, options);
  SendUntilReceived(testing::MakePose(own, 1), writer, reader);
  for (uint64_t tick = 2; tick <= 5; ++tick) {
    ASSERT_TRUE(writer.Write(testing::MakePose(other, tick)));
    ASSERT_TRUE(writer.Write(testing::MakePose(leader, tick)));
  }
  msg::Pose latest_leader;
  ASSERT_TRUE(WaitUntil(
      [&] { return reader.TryGetLatest(leader, latest_leader) && latest_leader.tick() == 5; }, 5s));
  EXPECT_FALSE(reader.Latest(other).has_value());

  // A re-chain: follow `other` instead of `leader`.
  ASSERT_TRUE(reader.SetOnlyRobotIds({own, other}));
  msg::Pose latest_other;
  ASSERT_TRUE(WaitUntil(
      [&] {
        EXPECT_TRUE(writer.Write(testing::MakePose(other, 6)));
        return reader.TryGetLatest(other, latest_other);
      },
      5s));
  EXPECT_EQ(latest_other.tick(), 6u);
}

// Every agent's pose reader filters by robot: the plant's pose writer keeps those filters for
// up to kMaxWriterSideFilters readers, not Fast DDS's 32 (beyond which it sends every sample to
// every reader: at N = 100, 68 agents took all 100 poses of every tick). Per-robot partitioned
// types have no filtered readers and keep Fast DDS's default.
TEST_F(DdsRoundTrip, PoseWritersKeepAFilterForEveryAgent) {
  Writer<msg::Pose> poses(sender_);
  EXPECT_EQ(poses.native().get_qos().writer_resource_limits().reader_filters_allocation.maximum,
            detail::kMaxWriterSideFilters);
  Writer<msg::WheelTorques> torques(sender_, ForRobots({TestRobotId(1)}));
  EXPECT_LT(torques.native().get_qos().writer_resource_limits().reader_filters_allocation.maximum,
            detail::kMaxWriterSideFilters);
}

// A flood of made-up robots cannot grow a reader: its DDS history keeps 1024 robots
// (max_instances), a reader told its robots refuses every other one before the mailbox. Fast
// DDS 2.9.1 frees the flood's instances once its writer is gone, and a new robot gets in again.
TEST_F(DdsRoundTrip, MadeUpRobotsCannotGrowAReaderWithoutBound) {
  const RobotId own = TestRobotId(1);
  Reader<msg::Assignment>::Options told;
  told.accept_robot_ids = {own};
  auto flooder = std::make_unique<Writer<msg::Assignment>>(sender_);
  Reader<msg::Assignment> own_only(receiver_, told);
  Reader<msg::Assignment> everyone(receiver_);
  ASSERT_TRUE(own_only.WaitForMatched(1, 10s) && everyone.WaitForMatched(1, 10s));
  ASSERT_TRUE(flooder->Write(testing::MakeAssignment(own, 7)));
  constexpr std::uint32_t kMadeUp = static_cast<std::uint32_t>(kMaxMailboxRobots) + 500;
  for (std::uint32_t i = 0; i < kMadeUp; ++i) {
    ASSERT_TRUE(flooder->Write(testing::MakeAssignment(100000 + i, 1)));
  }
  const std::uint32_t held = static_cast<std::uint32_t>(kMaxMailboxRobots) - 1;  // and own
  ASSERT_TRUE(WaitUntil([&] { return own_only.RefusedUnknownRobotCount() == held; }, 10s))
      << own_only.RefusedUnknownRobotCount();
  ASSERT_TRUE(WaitUntil([&] { return everyone.ReceivedCount() == held + 1; }, 10s))
      << everyone.ReceivedCount();
  std::this_thread::sleep_for(500ms);  // the rest, were they to come
  EXPECT_EQ(own_only.RefusedUnknownRobotCount(), held);
  EXPECT_EQ(own_only.Keys(), std::vector<RobotId>{own});
  EXPECT_EQ(own_only.Latest(own)->epoch(), 7u);
  // Which made-up robots are the ones held is not fixed: over a transport, a sample the socket
  // dropped is repaired after later ones took the history's room.
  EXPECT_EQ(everyone.Keys().size(), kMaxMailboxRobots);

  // The flooder goes; a new robot's assignment from another writer gets in again.
  flooder.reset();
  Writer<msg::Assignment> supervisor(sender_);
  const RobotId newcomer = TestRobotId(2);
  EXPECT_TRUE(WaitUntil(
      [&] {
        EXPECT_TRUE(supervisor.Write(testing::MakeAssignment(newcomer, 3)));
        return own_only.RefusedUnknownRobotCount() > held;
      },
      10s))
      << "Fast DDS did not free the gone writer's instances";
}

}  // namespace
}  // namespace convoy::dds
