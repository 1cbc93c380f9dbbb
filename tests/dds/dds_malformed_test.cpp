// A malformed sample from another participant (a boolean byte of 2, which fastcdr refuses with
// an exception that fastddsgen's deserialize does not catch; a truncated one, which Fast DDS
// 2.9.1 would hand over half read) is dropped and counted by a convoy reader, and the process
// goes on to take the next good sample. Before dds::CheckedPubSubType, the
// exception left Fast DDS's take_next_sample() and terminated the reading process.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include "dds_test_support.hpp"

namespace convoy::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using namespace std::chrono_literals;
using testing::TestDomainId;
using testing::TestParticipantConfig;
using testing::TestRobotId;
using testing::WaitUntil;

// Writes whatever bytes it is given as a sample of the Pose type (same type name and key).
class RawPoseType : public fdds::TopicDataType {
 public:
  struct Bytes {
    std::vector<unsigned char> payload;  // encapsulation and CDR body
    rtps::InstanceHandle_t key;
  };
  RawPoseType() {
    msg::PosePubSubType generated;
    setName(generated.getName());
    m_typeSize = generated.m_typeSize;
    m_isGetKeyDefined = true;
  }
  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    const Bytes& bytes = *static_cast<Bytes*>(data);
    std::memcpy(payload->data, bytes.payload.data(), bytes.payload.size());
    payload->length = static_cast<uint32_t>(bytes.payload.size());
    payload->encapsulation = CDR_LE;
    return true;
  }
  bool deserialize(rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<Bytes*>(data)->payload.size()); };
  }
  void* createData() override { return new Bytes(); }
  void deleteData(void* data) override { delete static_cast<Bytes*>(data); }
  bool getKey(void* data, rtps::InstanceHandle_t* handle, bool) override {
    *handle = static_cast<Bytes*>(data)->key;
    return true;
  }
};

TEST(DdsMalformed, ASampleFastcdrCannotReadIsDroppedAndTheReaderGoesOn) {
  const uint32_t domain_id = TestDomainId();
  const RobotId robot = TestRobotId(1);
  Participant receiver(TestParticipantConfig(domain_id, "malformed_receiver"));
  Participant sender(TestParticipantConfig(domain_id, "malformed_sender"));
  Reader<msg::Pose> reader(receiver);
  Writer<msg::Pose> good(sender);

  // A good pose, serialized, with its `valid` byte (CDR body offset 48) set to 2.
  msg::PosePubSubType generated;
  msg::Pose pose = testing::MakePose(robot, 7);
  pose.valid(true);
  rtps::SerializedPayload_t payload(generated.getSerializedSizeProvider(&pose)());
  ASSERT_TRUE(generated.serialize(&pose, &payload));
  RawPoseType::Bytes bad;
  bad.payload.assign(payload.data, payload.data + payload.length);
  ASSERT_EQ(bad.payload[4 + 48], 1) << "the valid byte moved: the IDL changed";
  bad.payload[4 + 48] = 2;
  ASSERT_TRUE(generated.getKey(&pose, &bad.key));

  fdds::DomainParticipant* raw = fdds::DomainParticipantFactory::get_instance()->create_participant(
      domain_id, fdds::PARTICIPANT_QOS_DEFAULT);
  ASSERT_NE(raw, nullptr);
  fdds::TypeSupport raw_type(new RawPoseType());
  ASSERT_EQ(raw_type.register_type(raw), ReturnCode::RETCODE_OK);
  fdds::Topic* topic =
      raw->create_topic(kPoseTopic, raw_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::Publisher* publisher = raw->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  qos.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
  fdds::DataWriter* forger = publisher->create_datawriter(topic, qos);
  ASSERT_NE(forger, nullptr);

  ASSERT_TRUE(reader.WaitForMatched(2, 10s));
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(forger->write(&bad));
    std::this_thread::sleep_for(5ms);
  }
  // And truncated after its tick: Fast DDS 2.9.1 would hand it over half read.
  RawPoseType::Bytes truncated = bad;
  truncated.payload.resize(4 + 16);
  truncated.payload[4 + 8] = 9;  // tick 9
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(forger->write(&truncated));
    std::this_thread::sleep_for(5ms);
  }
  // Best effort, keep-last 1: a sample may be overwritten before it is taken.
  EXPECT_TRUE(WaitUntil([&] { return reader.RefusedMalformedCount() >= 10; }, 5s))
      << reader.RefusedMalformedCount() << " of 40 refused";
  EXPECT_FALSE(reader.Latest(robot)) << "a malformed sample reached the mailbox";
  EXPECT_EQ(reader.ReceivedCount(), 0u);
  // Still alive and reading: the next good sample arrives.
  msg::Pose next = testing::MakePose(robot, 8);
  EXPECT_TRUE(WaitUntil(
      [&] {
        EXPECT_TRUE(good.Write(next));
        const std::optional<msg::Pose> latest = reader.Latest(robot);
        return latest && latest->tick() == 8u;
      },
      10s));

  publisher->delete_datawriter(forger);
  raw->delete_publisher(publisher);
  raw->delete_topic(topic);
  fdds::DomainParticipantFactory::get_instance()->delete_participant(raw);
}

}  // namespace
}  // namespace convoy::dds
