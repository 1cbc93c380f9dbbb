// EXCLUSIVE ownership of assignments (a primary and a standby supervisor): while the stronger
// writer is alive its samples win and the weaker one's are dropped; once it stops asserting
// its MANUAL_BY_TOPIC liveliness (a dead or hung supervisor) the reader takes the weaker
// writer's samples within about one assignment lease, and is told the stronger one was lost.
// The test prints the hand-over time it checks.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <thread>

#include "dds_test_support.hpp"

namespace convoy::dds {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using testing::TestDomainId;
using testing::TestParticipantConfig;
using testing::TestRobotId;
using testing::WaitUntil;

WriterOptions Strength(std::uint32_t strength) {
  WriterOptions options;
  options.ownership_strength = strength;
  return options;
}

TEST(DdsOwnership, StrongerAliveWriterWinsUntilItsLivelinessLapses) {
  const uint32_t domain = TestDomainId();
  const RobotId robot = TestRobotId(1);
  Participant primary_participant(TestParticipantConfig(domain, "primary"));
  Participant standby_participant(TestParticipantConfig(domain, "standby"));
  Participant agent_participant(TestParticipantConfig(domain, "agent"));
  Writer<msg::Assignment> primary(primary_participant, Strength(kPrimaryAssignmentStrength));
  Writer<msg::Assignment> standby(standby_participant, Strength(kStandbyAssignmentStrength));

  std::atomic<int> lost_notifications = 0;
  Reader<msg::Assignment>::Options options;
  options.on_liveliness_changed = [&](const LivelinessChange& change) {
    if (!change.alive && change.writer == primary.handle()) ++lost_notifications;
  };
  Reader<msg::Assignment> agent(agent_participant, std::move(options));
  ASSERT_TRUE(agent.WaitForMatched(2, 10s));
  ASSERT_TRUE(primary.WaitForMatched(1, 10s));
  ASSERT_TRUE(standby.WaitForMatched(1, 10s));

  auto epoch_at_agent = [&] {
    const std::optional<msg::Assignment> latest = agent.Latest(robot);
    return latest ? latest->epoch() : 0u;
  };
  ASSERT_TRUE(primary.Write(testing::MakeAssignment(robot, 1)));
  ASSERT_TRUE(WaitUntil([&] { return epoch_at_agent() == 1; }, 5s));

  // The primary keeps asserting: the standby's newer epochs are dropped, for a while.
  const auto both_until = Clock::now() + 1s;
  for (uint32_t epoch = 2; Clock::now() < both_until; ++epoch) {
    ASSERT_TRUE(primary.AssertLiveliness());
    ASSERT_TRUE(standby.Write(testing::MakeAssignment(robot, 100 + epoch)));
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_EQ(epoch_at_agent(), 1u) << "the weaker writer's sample won while the stronger lived";
  EXPECT_EQ(lost_notifications.load(), 0);

  // The primary falls silent; the standby writes every 20 ms.
  const auto silent_at = Clock::now();
  std::uint32_t epoch = 200;
  while (epoch_at_agent() < 200 && Clock::now() - silent_at < 5s) {
    ASSERT_TRUE(standby.Write(testing::MakeAssignment(robot, ++epoch)));
    std::this_thread::sleep_for(20ms);
  }
  const double handover_s = std::chrono::duration<double>(Clock::now() - silent_at).count();
  std::printf(
      "ownership hand-over %.3f s after the stronger writer's last assertion (lease %d ms)\n",
      handover_s, kAssignmentLivelinessLeaseMs);
  EXPECT_GE(epoch_at_agent(), 200u);
  EXPECT_GT(handover_s, kAssignmentLivelinessLeaseMs * 1e-3 * 0.5) << "no ownership at all?";
  EXPECT_LT(handover_s, kAssignmentLivelinessLeaseMs * 1e-3 + 0.4);
  EXPECT_TRUE(WaitUntil([&] { return lost_notifications.load() > 0; }, 2s));
}

TEST(DdsOwnership, StrengthNeedsAnExclusiveProfile) {
  Participant participant(TestParticipantConfig(TestDomainId(), "shared"));
  try {
    Writer<msg::Pose> writer(participant, kPoseTopic, kControlWriterProfile, Strength(7));
    FAIL() << "a strength on a SHARED profile was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("EXCLUSIVE"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find(kControlWriterProfile), std::string::npos);
  }
}

}  // namespace
}  // namespace convoy::dds

namespace convoy::dds {
namespace {

// A late or restarted agent gets its current assignment from the owner's history
// (transient-local), whether or not the owner asserted liveliness since.
TEST(DdsOwnership, LateReaderGetsTheOwnersTransientLocalSamples) {
  const uint32_t domain = TestDomainId();
  Participant primary_participant(TestParticipantConfig(domain, "primary"));
  Writer<msg::Assignment> primary(primary_participant, Strength(kPrimaryAssignmentStrength));
  for (int index = 1; index <= 3; ++index) {
    ASSERT_TRUE(primary.Write(testing::MakeAssignment(TestRobotId(index), 7)));
  }
  std::atomic<bool> stop = false;
  std::thread asserting([&] {
    while (!stop) {
      primary.AssertLiveliness();
      std::this_thread::sleep_for(50ms);
    }
  });
  std::this_thread::sleep_for(300ms);
  const auto joined = Clock::now();
  Participant late_participant(TestParticipantConfig(domain, "late_agent"));
  Reader<msg::Assignment> late(late_participant);
  const bool all = WaitUntil(
      [&] {
        for (int index = 1; index <= 3; ++index) {
          if (!late.Latest(TestRobotId(index))) return false;
        }
        return true;
      },
      5s);
  const double late_s = std::chrono::duration<double>(Clock::now() - joined).count();
  stop = true;
  asserting.join();
  std::printf("late reader: the owner's 3 transient-local samples %.3f s after joining\n", late_s);
  EXPECT_TRUE(all) << "received " << late.ReceivedCount() << " of 3";
  // convoy ctl listens 1.5 s; with the 3 s default heartbeat period this took 3.4 s.
  EXPECT_LT(late_s, 1.5);
}

}  // namespace
}  // namespace convoy::dds
