// Assignments are transient-local, keep-last 1 per robot: a reader created after they were
// published (a late or restarted agent) receives the latest assignment of every robot. The
// plant's forwarded answers (AnswerBatch) are transient-local for the recorder: a recorder
// created after the plant wrote batches receives every batch the writer still holds (the last
// kAnswersHistoryDepth), in order, and then the new ones.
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

TEST(DdsTransientLocal, LateRecorderReceivesTheAnswerBatchesThePlantHolds) {
  const uint32_t domain_id = TestDomainId();
  const RobotId robot = TestRobotId(3);
  constexpr int kWrittenBefore = kAnswersHistoryDepth + 16;  // the oldest 16 are gone
  const auto batch_of = [robot](std::uint64_t sequence) {
    msg::AnswerBatch batch;
    batch.sequence_number(sequence);
    for (std::uint64_t k = 0; k < 4; ++k) {
      batch.answers().push_back(testing::MakeTorques(robot, 4 * sequence + k));
    }
    return batch;
  };

  Participant plant(TestParticipantConfig(domain_id, "transient_local_answers_plant"));
  Writer<msg::AnswerBatch> writer(plant);
  for (int sequence = 0; sequence < kWrittenBefore; ++sequence) {
    ASSERT_TRUE(writer.Write(batch_of(static_cast<std::uint64_t>(sequence))));
  }
  ASSERT_EQ(writer.MatchedCount(), 0);

  std::mutex mutex;
  std::vector<msg::AnswerBatch> recorded;
  Reader<msg::AnswerBatch>::Options options;
  options.on_sample = [&](const msg::AnswerBatch& batch, const SampleMeta&) {
    std::lock_guard lock(mutex);
    recorded.push_back(batch);
  };
  Participant recorder(TestParticipantConfig(domain_id, "transient_local_answers_recorder"));
  Reader<msg::AnswerBatch> reader(recorder, std::move(options));
  ASSERT_TRUE(writer.WaitForMatched(1, 15s));
  constexpr int kWrittenAfter = 8;
  for (int i = 0; i < kWrittenAfter; ++i) {
    ASSERT_TRUE(writer.Write(batch_of(static_cast<std::uint64_t>(kWrittenBefore + i))));
  }
  // The recorder gets what the writer holds when their handshake settles: the newest
  // kAnswersHistoryDepth, and if it settles before the new batches went out, up to 8 older ones
  // too (they were in the history then). Older ones the new batches pushed out of the history
  // before they were sent are skipped (a GAP): measured in a CI run, 16 and then 24 to 87.
  constexpr std::uint64_t kNewest = kWrittenBefore + kWrittenAfter - 1;
  ASSERT_TRUE(WaitUntil(
      [&] {
        std::lock_guard lock(mutex);
        return !recorded.empty() && recorded.back().sequence_number() == kNewest;
      },
      15s))
      << "the recorder got " << recorded.size() << " batches, not the newest";
  std::lock_guard lock(mutex);
  ASSERT_GE(recorded.size(), static_cast<std::size_t>(kAnswersHistoryDepth));
  ASSERT_LE(recorded.size(), static_cast<std::size_t>(kAnswersHistoryDepth + kWrittenAfter));
  for (std::size_t i = 0; i < recorded.size(); ++i) {
    const std::uint64_t sequence = recorded[i].sequence_number();
    if (i > 0) {
      EXPECT_GT(sequence, recorded[i - 1].sequence_number()) << "each once, in order";
    }
    EXPECT_TRUE(recorded[i] == batch_of(sequence)) << "batch " << sequence << " intact";
  }
  // None of the newest kAnswersHistoryDepth is missing: they are at the end, one after another.
  const std::size_t newest = recorded.size() - kAnswersHistoryDepth;
  for (std::size_t i = 0; i < static_cast<std::size_t>(kAnswersHistoryDepth); ++i) {
    EXPECT_EQ(recorded[newest + i].sequence_number(), kNewest + 1 - kAnswersHistoryDepth + i)
        << "the writer's history at the end, each batch of it";
  }
}

}  // namespace
}  // namespace convoy::dds
