// deploy/dds/convoy_profiles.xml loads and every profile yields the QoS it documents; setup
// errors name the topic and the profile at fault.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "dds_test_support.hpp"

namespace convoy::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using testing::TestDomainId;
using testing::TestParticipantConfig;

double Seconds(const eprosima::fastrtps::Duration_t& duration) {
  return duration.seconds + duration.nanosec * 1e-9;
}

fdds::DomainParticipantQos ParticipantQos(const std::string& profile) {
  fdds::DomainParticipantQos qos;
  const ReturnCode code =
      fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(profile,
                                                                                       qos);
  EXPECT_EQ(code, ReturnCode::RETCODE_OK) << profile;
  return qos;
}

TEST(DdsProfiles, FileResolvesAndLoadsTwice) {
  const std::string path = ResolveProfilesFile();
  EXPECT_TRUE(path.ends_with("deploy/dds/convoy_profiles.xml")) << path;
  LoadProfilesFile(path);
  LoadProfilesFile(path);  // a second load (every Participant loads it) is harmless
}

TEST(DdsProfiles, MissingOrMalformedFileIsRejectedWithItsPath) {
  EXPECT_THROW(ResolveProfilesFile("/nonexistent/convoy_profiles.xml"), std::runtime_error);
  try {
    LoadProfilesFile("/nonexistent/convoy_profiles.xml");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/convoy_profiles.xml"), std::string::npos)
        << error.what();
  }
  const std::filesystem::path malformed = std::filesystem::temp_directory_path() /
                                          ("convoy_malformed_" + std::to_string(getpid()) + ".xml");
  {
    std::ofstream out(malformed);
    out << "<dds><profiles><participant profile_name=\"broken\"><rtps></participant>";
  }
  EXPECT_THROW(LoadProfilesFile(malformed.string()), std::runtime_error);
  std::filesystem::remove(malformed);
}

TEST(DdsProfiles, ParticipantProfilesSelectTransportsAndDiscovery) {
  LoadProfilesFile(ResolveProfilesFile());

  const fdds::DomainParticipantQos by_default = ParticipantQos(kDefaultParticipantProfile);
  EXPECT_TRUE(by_default.transport().use_builtin_transports);
  EXPECT_EQ(by_default.wire_protocol().builtin.discovery_config.discoveryProtocol,
            eprosima::fastrtps::rtps::DiscoveryProtocol_t::SIMPLE);

  const fdds::DomainParticipantQos udp_only = ParticipantQos(kUdpOnlyParticipantProfile);
  EXPECT_FALSE(udp_only.transport().use_builtin_transports);
  ASSERT_EQ(udp_only.transport().user_transports.size(), 1u);
  EXPECT_NE(dynamic_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(
                udp_only.transport().user_transports.front().get()),
            nullptr);

  for (const char* profile :
       {kDiscoveryClientParticipantProfile, kDiscoveryClientUdpOnlyParticipantProfile}) {
    SCOPED_TRACE(profile);
    const fdds::DomainParticipantQos client = ParticipantQos(profile);
    const auto& discovery = client.wire_protocol().builtin.discovery_config;
    EXPECT_EQ(discovery.discoveryProtocol, eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT);
    ASSERT_EQ(discovery.m_DiscoveryServers.size(), 1u);
    const auto& locators = discovery.m_DiscoveryServers.front().metatrafficUnicastLocatorList;
    ASSERT_EQ(locators.size(), 1u);
    EXPECT_EQ(locators.begin()->port, 11811u);
  }
  EXPECT_FALSE(
      ParticipantQos(kDiscoveryClientUdpOnlyParticipantProfile).transport().use_builtin_transports);
  // More than ~101 participants per host and domain need more port tries than the default 100.
  for (const char* profile :
       {kDefaultParticipantProfile, kUdpOnlyParticipantProfile, kDiscoveryClientParticipantProfile,
        kDiscoveryClientUdpOnlyParticipantProfile}) {
    EXPECT_EQ(ParticipantQos(profile).wire_protocol().builtin.mutation_tries, 400u) << profile;
    // Two send buffers up front, more when needed (not one of 64 KB per thread).
    const fdds::DomainParticipantQos qos = ParticipantQos(profile);
    EXPECT_EQ(qos.allocation().send_buffers.preallocated_number, 2u) << profile;
    EXPECT_TRUE(qos.allocation().send_buffers.dynamic) << profile;
  }
}

// Endpoint QoS is read through a live participant's publisher/subscriber.
class DdsProfilesEndpoints : public ::testing::Test {
 protected:
  DdsProfilesEndpoints() : participant_(TestParticipantConfig(TestDomainId(), "profiles_test")) {}

  fdds::DataWriterQos WriterQos(const std::string& profile) {
    fdds::DataWriterQos qos;
    EXPECT_EQ(participant_.publisher().get_datawriter_qos_from_profile(profile, qos),
              ReturnCode::RETCODE_OK)
        << profile;
    return qos;
  }
  fdds::DataReaderQos ReaderQos(const std::string& profile) {
    fdds::DataReaderQos qos;
    EXPECT_EQ(participant_.subscriber().get_datareader_qos_from_profile(profile, qos),
              ReturnCode::RETCODE_OK)
        << profile;
    return qos;
  }

  Participant participant_;
};

TEST_F(DdsProfilesEndpoints, ControlStreamsAreBestEffortKeepLastOnePerRobot) {
  const fdds::DataWriterQos writer = WriterQos(kControlWriterProfile);
  const fdds::DataReaderQos reader = ReaderQos(kControlReaderProfile);
  EXPECT_EQ(writer.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(reader.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(writer.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(writer.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(writer.history().depth, 1);
  EXPECT_EQ(reader.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(reader.history().depth, 1);
  EXPECT_EQ(writer.publish_mode().kind, fdds::SYNCHRONOUS_PUBLISH_MODE);
  // Writers: unlimited instances (the Fast DDS default of 10 would cap a convoy at 10 robots).
  // Readers: the robot limit, so that a flood of made-up robot ids cannot grow their history.
  EXPECT_LE(writer.resource_limits().max_instances, 0);
  EXPECT_EQ(reader.resource_limits().max_instances, static_cast<std::int32_t>(kMaxMailboxRobots));
}

// The agents' torques are a control stream (best effort, keep-last 1 per robot): written once, to
// the plant; the record gets them from the plant's forwarded batches (below).
TEST_F(DdsProfilesEndpoints, TorquesAreAControlStream) {
  EXPECT_STREQ(TopicTraits<msg::WheelTorques>::kWriterProfile, kControlWriterProfile);
  EXPECT_STREQ(TopicTraits<msg::WheelTorques>::kReaderProfile, kControlReaderProfile);
}

// The plant's forwarded answers: reliable and transient-local (a complete record, also of the
// batches written before the recorder matched), keep-last so that the plant never blocks.
TEST_F(DdsProfilesEndpoints, AnswerBatchesAreReliableTransientLocalKeepLast) {
  const fdds::DataWriterQos writer = WriterQos(kAnswersWriterProfile);
  const fdds::DataReaderQos reader = ReaderQos(kAnswersReaderProfile);
  EXPECT_EQ(writer.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(reader.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(writer.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(reader.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(writer.history().kind, fdds::KEEP_LAST_HISTORY_QOS);  // never blocks the plant
  EXPECT_EQ(writer.history().depth, kAnswersHistoryDepth);
  EXPECT_EQ(reader.history().depth, kAnswersHistoryDepth);
  EXPECT_EQ(writer.resource_limits().max_samples, kAnswersHistoryDepth);
  EXPECT_EQ(reader.resource_limits().max_samples, kAnswersHistoryDepth);
  EXPECT_EQ(writer.publish_mode().kind, fdds::SYNCHRONOUS_PUBLISH_MODE);
  // A missed batch is repaired within a heartbeat, well within the history.
  EXPECT_LE(Seconds(writer.reliable_writer_qos().times.heartbeatPeriod), 0.02);
  EXPECT_STREQ(TopicTraits<msg::AnswerBatch>::kWriterProfile, kAnswersWriterProfile);
  EXPECT_STREQ(TopicTraits<msg::AnswerBatch>::kReaderProfile, kAnswersReaderProfile);
}

TEST_F(DdsProfilesEndpoints, AssignmentsAreReliableTransientLocalKeepLastOne) {
  const fdds::DataWriterQos writer = WriterQos(kAssignmentWriterProfile);
  const fdds::DataReaderQos reader = ReaderQos(kAssignmentReaderProfile);
  EXPECT_EQ(writer.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(reader.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(writer.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(reader.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(writer.history().depth, 1);
  EXPECT_EQ(reader.history().depth, 1);
  EXPECT_LE(writer.resource_limits().max_instances, 0);
  EXPECT_EQ(reader.resource_limits().max_instances, static_cast<std::int32_t>(kMaxMailboxRobots));
  // A primary and a standby supervisor: the stronger alive writer owns each robot's
  // assignment, and a dead writer loses liveliness (so ownership) within the lease.
  EXPECT_EQ(writer.ownership().kind, fdds::EXCLUSIVE_OWNERSHIP_QOS);
  EXPECT_EQ(reader.ownership().kind, fdds::EXCLUSIVE_OWNERSHIP_QOS);
  EXPECT_EQ(writer.liveliness().kind, fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS);
  EXPECT_DOUBLE_EQ(Seconds(writer.liveliness().lease_duration),
                   kAssignmentLivelinessLeaseMs * 1e-3);
  EXPECT_EQ(reader.liveliness().kind, fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS);
  EXPECT_DOUBLE_EQ(Seconds(reader.liveliness().lease_duration),
                   kAssignmentLivelinessLeaseMs * 1e-3);
  EXPECT_GT(kPrimaryAssignmentStrength, kStandbyAssignmentStrength);
  // A late reader of a MANUAL_BY_TOPIC writer gets the history at the next heartbeat.
  EXPECT_LE(Seconds(writer.reliable_writer_qos().times.heartbeatPeriod), 0.1);
}

// Run events: every one reaches the plant's summary, also from a process that writes one and
// exits (a recorder failing at once): reliable, transient-local, and repaired within 100 ms for
// a reader that matched after the sample went out.
TEST_F(DdsProfilesEndpoints, EventsAreReliableTransientLocalWithAFastHeartbeat) {
  const fdds::DataWriterQos writer = WriterQos(kEventWriterProfile);
  const fdds::DataReaderQos reader = ReaderQos(kEventReaderProfile);
  EXPECT_EQ(writer.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(reader.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(writer.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(reader.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_LE(Seconds(writer.reliable_writer_qos().times.heartbeatPeriod), 0.1);
  // No shared-memory pool of 4096 events in every process (2.3 MB resident each).
  EXPECT_EQ(writer.data_sharing().kind(), fdds::OFF);
}

TEST_F(DdsProfilesEndpoints, RecordSummaryIsReliableTransientLocalShared) {
  const fdds::DataWriterQos writer = WriterQos(kRecordSummaryWriterProfile);
  const fdds::DataReaderQos reader = ReaderQos(kRecordSummaryReaderProfile);
  EXPECT_EQ(writer.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(reader.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(writer.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(writer.ownership().kind, fdds::SHARED_OWNERSHIP_QOS);
  EXPECT_EQ(reader.ownership().kind, fdds::SHARED_OWNERSHIP_QOS);
}

TEST_F(DdsProfilesEndpoints, StatusHasManualByTopicLivelinessAndDeadline) {
  const fdds::DataWriterQos writer = WriterQos(kStatusWriterProfile);
  const fdds::DataReaderQos reader = ReaderQos(kStatusReaderProfile);
  EXPECT_EQ(writer.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(writer.liveliness().kind, fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS);
  EXPECT_EQ(reader.liveliness().kind, fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS);
  EXPECT_DOUBLE_EQ(Seconds(writer.liveliness().lease_duration), kStatusLivelinessLeaseMs * 1e-3);
  EXPECT_DOUBLE_EQ(Seconds(reader.liveliness().lease_duration), kStatusLivelinessLeaseMs * 1e-3);
  EXPECT_DOUBLE_EQ(Seconds(writer.deadline().period), kStatusDeadlineMs * 1e-3);
  EXPECT_DOUBLE_EQ(Seconds(reader.deadline().period), kStatusDeadlineMs * 1e-3);
  EXPECT_EQ(reader.resource_limits().max_instances, static_cast<std::int32_t>(kMaxMailboxRobots));
}

TEST_F(DdsProfilesEndpoints, CommandsAreReliable) {
  EXPECT_EQ(WriterQos(kCommandWriterProfile).reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(ReaderQos(kCommandReaderProfile).reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(WriterQos(kCommandWriterProfile).history().depth, 32);
}

TEST_F(DdsProfilesEndpoints, UnknownProfileErrorNamesTopicAndProfile) {
  try {
    Writer<msg::Pose> writer(participant_, kPoseTopic, "no_such_profile");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("creating writer for topic 'convoy/pose' with profile 'no_such_profile'"),
              std::string::npos)
        << what;
  }
  try {
    Reader<msg::Pose> reader(participant_, kPoseTopic, "no_such_profile");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("creating reader for topic 'convoy/pose'"),
              std::string::npos)
        << error.what();
  }
}

TEST_F(DdsProfilesEndpoints, TopicNameCannotBeReusedWithAnotherType) {
  Writer<msg::Pose> pose_writer(participant_);
  EXPECT_THROW(Writer<msg::WheelTorques>(participant_, kPoseTopic, kControlWriterProfile),
               std::runtime_error);
}

TEST(DdsProfilesParticipant, UnknownParticipantProfileIsRejected) {
  EXPECT_THROW(Participant(TestParticipantConfig(TestDomainId(), "x", "no_such_participant")),
               std::runtime_error);
}

TEST_F(DdsProfilesEndpoints, WaitForMatchedTimesOutWithoutPeers) {
  Writer<msg::Command> writer(participant_);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(writer.WaitForMatched(1, std::chrono::milliseconds(100)));
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(100));
  EXPECT_EQ(writer.MatchedCount(), 0);
}

}  // namespace
}  // namespace convoy::dds

namespace convoy::dds {
namespace {

// Concurrent launches and tests claim DDS domains host-wide; a held domain is not handed out
// again until its claim is released.
TEST(DomainClaim, AHeldDomainIsNotClaimedTwice) {
  DomainClaim first = DomainClaim::ClaimFree(200, 229, 7);
  EXPECT_FALSE(DomainClaim::TryClaim(first.domain_id()).has_value());
  DomainClaim second = DomainClaim::ClaimFree(200, 229, 7);
  EXPECT_NE(second.domain_id(), first.domain_id());
  const std::uint32_t released = first.domain_id();
  { DomainClaim moved = std::move(first); }  // released with the moved-to claim
  EXPECT_TRUE(DomainClaim::TryClaim(released).has_value());
  EXPECT_FALSE(DomainClaim::TryClaim(233).has_value());
  EXPECT_THROW(DomainClaim::ClaimFree(10, 5), std::invalid_argument);
}

}  // namespace
}  // namespace convoy::dds
