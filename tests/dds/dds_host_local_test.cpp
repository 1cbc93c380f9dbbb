// ParticipantConfig::host_local_user_data: a participant that announces a shared-memory locator
// for user data and no UDP one (what `convoy launch` gives every process on one host), still
// exchanges samples both ways with a plain participant on the same host (a test's stand-in,
// `convoy ctl`), and a profile without shared memory is refused with the reason.
#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <stdexcept>
#include <string>

#include "dds_test_support.hpp"

namespace convoy::dds {
namespace {

using namespace std::chrono_literals;
using testing::TestDomainId;
using testing::TestParticipantConfig;
using testing::TestRobotId;
using testing::WaitUntil;

ParticipantConfig HostLocal(uint32_t domain_id, const std::string& name,
                            const std::string& profile = kDefaultParticipantProfile) {
  ParticipantConfig config = TestParticipantConfig(domain_id, name, profile);
  config.host_local_user_data = true;
  return config;
}

// The peer called `name` as `participant`'s discovery saw it, once it has.
std::optional<PeerState> PeerNamed(const Participant& participant, const std::string& name) {
  std::optional<PeerState> found;
  WaitUntil(
      [&] {
        for (const PeerState& peer : participant.Peers()) {
          if (peer.name == name) found = peer;
        }
        return found.has_value();
      },
      10s);
  return found;
}

// Writes `pose` every 50 ms until `reader` has it (best effort: the first writes may precede
// the reader's side of the match).
bool Delivered(Writer<msg::Pose>& writer, Reader<msg::Pose>& reader, const msg::Pose& pose) {
  if (!writer.WaitForMatched(1, 10s) || !reader.WaitForMatched(1, 10s)) return false;
  msg::Pose received;
  return WaitUntil(
      [&] {
        EXPECT_TRUE(writer.Write(pose));
        return WaitUntil(
            [&] {
              return reader.TryGetLatest(pose.robot_id(), received) &&
                     received.tick() == pose.tick();
            },
            50ms);
      },
      10s);
}

TEST(DdsHostLocal, AnnouncesNoUdpLocatorForUserDataAndTalksToAPlainParticipant) {
  const uint32_t domain_id = TestDomainId();
  Participant host_local(HostLocal(domain_id, "host_local_one"));
  Participant plain(TestParticipantConfig(domain_id, "plain_one"));
  // Both ways: plain -> host-local reaches its shared-memory locator, host-local -> plain
  // writes to the plain reader's locators (shared memory among them).
  Writer<msg::Pose> to_host_local(plain);
  Reader<msg::Pose> host_local_reader(host_local);
  EXPECT_TRUE(Delivered(to_host_local, host_local_reader, testing::MakePose(TestRobotId(1), 7)));
  Writer<msg::Pose> from_host_local(host_local);
  Reader<msg::Pose> plain_reader(plain);
  EXPECT_TRUE(Delivered(from_host_local, plain_reader, testing::MakePose(TestRobotId(2), 9)));

  // What each writer announced: the plain one a UDP locator too (the built-in transports).
  const std::optional<PeerState> seen_by_plain = PeerNamed(plain, "host_local_one");
  const std::optional<PeerState> seen_by_host_local = PeerNamed(host_local, "plain_one");
  ASSERT_TRUE(seen_by_plain && seen_by_host_local) << "the two did not discover each other";
  EXPECT_FALSE(seen_by_plain->user_data_over_udp);
  EXPECT_TRUE(seen_by_host_local->user_data_over_udp);
}

TEST(DdsHostLocal, TwoHostLocalParticipantsExchangeSamples) {
  const uint32_t domain_id = TestDomainId();
  Participant writer_side(HostLocal(domain_id, "host_local_writer"));
  Participant reader_side(HostLocal(domain_id, "host_local_reader"));
  Writer<msg::Pose> writer(writer_side);
  Reader<msg::Pose> reader(reader_side);
  EXPECT_TRUE(Delivered(writer, reader, testing::MakePose(TestRobotId(3), 11)));
  const std::optional<PeerState> peer = PeerNamed(reader_side, "host_local_writer");
  ASSERT_TRUE(peer.has_value());
  EXPECT_FALSE(peer->user_data_over_udp);
}

TEST(DdsHostLocal, AProfileWithoutSharedMemoryIsRefusedWithTheReason) {
  try {
    Participant participant(
        HostLocal(TestDomainId(), "host_local_udp", kUdpOnlyParticipantProfile));
    FAIL() << "a UDP-only participant was made host-local";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("shared-memory transport"), std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace convoy::dds
