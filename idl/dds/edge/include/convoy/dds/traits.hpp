#pragma once
// Per message type: the generated TopicDataType (made safe, checked_type.hpp), its topic and its
// QoS profiles, and how to read its key. Writer<T> and Reader<T> use these defaults unless told
// otherwise.
#include <cstdint>
#include <string>

#include "convoy/dds/checked_type.hpp"
#include "convoy/dds/topics.hpp"
#include "convoy/msg/convoyPubSubTypes.h"

namespace convoy::dds {

// The key of the per-robot mailbox (Reader<T>::TryGetLatest): a robot id.
using RobotId = uint32_t;

// "robot_<id>": the partition of robot `id`'s torques and status (topics.hpp).
inline std::string RobotPartition(RobotId id) { return kRobotPartitionPrefix + std::to_string(id); }

// kRobotPartitioned: the type's writers publish in their robots' partitions (WriterOptions::
// robot_ids) and its readers accept a robot's sample only from a writer in its partition.
template <typename T>
struct TopicTraits;  // specialised below for every convoy message type

template <>
struct TopicTraits<msg::Pose> {
  using PubSubType = CheckedPubSubType<msg::PosePubSubType>;
  static constexpr const char* kTopic = kPoseTopic;
  static constexpr const char* kWriterProfile = kControlWriterProfile;
  static constexpr const char* kReaderProfile = kControlReaderProfile;
  static constexpr bool kKeyed = true;
  static constexpr bool kRobotPartitioned = false;
  static RobotId KeyOf(const msg::Pose& sample) { return sample.robot_id(); }
};

// Not keyed (keep-last 1: the newest frame); each pose inside names its robot.
template <>
struct TopicTraits<msg::PoseFrame> {
  using PubSubType = CheckedPubSubType<msg::PoseFramePubSubType>;
  static constexpr const char* kTopic = kPoseFrameTopic;
  static constexpr const char* kWriterProfile = kPoseFrameWriterProfile;
  static constexpr const char* kReaderProfile = kPoseFrameReaderProfile;
  static constexpr bool kKeyed = false;
  static constexpr bool kRobotPartitioned = false;
  static RobotId KeyOf(const msg::PoseFrame&) { return 0; }
};

template <>
struct TopicTraits<msg::WheelTorques> {
  using PubSubType = CheckedPubSubType<msg::WheelTorquesPubSubType>;
  static constexpr const char* kTopic = kTorquesTopic;
  static constexpr const char* kWriterProfile = kControlWriterProfile;
  static constexpr const char* kReaderProfile = kControlReaderProfile;
  static constexpr bool kKeyed = true;
  static constexpr bool kRobotPartitioned = true;
  static RobotId KeyOf(const msg::WheelTorques& sample) { return sample.robot_id(); }
};

template <>
struct TopicTraits<msg::Assignment> {
  using PubSubType = CheckedPubSubType<msg::AssignmentPubSubType>;
  static constexpr const char* kTopic = kAssignmentTopic;
  static constexpr const char* kWriterProfile = kAssignmentWriterProfile;
  static constexpr const char* kReaderProfile = kAssignmentReaderProfile;
  static constexpr bool kKeyed = true;
  static constexpr bool kRobotPartitioned = false;
  static RobotId KeyOf(const msg::Assignment& sample) { return sample.robot_id(); }
};

template <>
struct TopicTraits<msg::AgentStatus> {
  using PubSubType = CheckedPubSubType<msg::AgentStatusPubSubType>;
  static constexpr const char* kTopic = kStatusTopic;
  static constexpr const char* kWriterProfile = kStatusWriterProfile;
  static constexpr const char* kReaderProfile = kStatusReaderProfile;
  static constexpr bool kKeyed = true;
  static constexpr bool kRobotPartitioned = true;
  static RobotId KeyOf(const msg::AgentStatus& sample) { return sample.robot_id(); }
};

// Command is not keyed on the wire; the mailbox files it under its target robot.
template <>
struct TopicTraits<msg::Command> {
  using PubSubType = CheckedPubSubType<msg::CommandPubSubType>;
  static constexpr const char* kTopic = kCommandTopic;
  static constexpr const char* kWriterProfile = kCommandWriterProfile;
  static constexpr const char* kReaderProfile = kCommandReaderProfile;
  static constexpr bool kKeyed = false;
  static constexpr bool kRobotPartitioned = false;
  static RobotId KeyOf(const msg::Command& sample) { return sample.target_robot_id(); }
};

template <>
struct TopicTraits<msg::RunEvent> {
  using PubSubType = CheckedPubSubType<msg::RunEventPubSubType>;
  static constexpr const char* kTopic = kEventTopic;
  static constexpr const char* kWriterProfile = kEventWriterProfile;
  static constexpr const char* kReaderProfile = kEventReaderProfile;
  static constexpr bool kKeyed = false;
  static constexpr bool kRobotPartitioned = false;
  static RobotId KeyOf(const msg::RunEvent& sample) { return sample.robot_id(); }
};

// Plant progress: best effort, latest only (the control profiles; not keyed, mailbox key 0).
template <>
struct TopicTraits<msg::PlantStatus> {
  using PubSubType = CheckedPubSubType<msg::PlantStatusPubSubType>;
  static constexpr const char* kTopic = kPlantStatusTopic;
  static constexpr const char* kWriterProfile = kControlWriterProfile;
  static constexpr const char* kReaderProfile = kControlReaderProfile;
  static constexpr bool kKeyed = false;
  static constexpr bool kRobotPartitioned = false;
  static RobotId KeyOf(const msg::PlantStatus&) { return 0; }
};

// The recorder's account of its record: reliable and transient-local (not keyed, so keep-last
// 1 overall), shared ownership.
template <>
struct TopicTraits<msg::RecordSummary> {
  using PubSubType = CheckedPubSubType<msg::RecordSummaryPubSubType>;
  static constexpr const char* kTopic = kRecordSummaryTopic;
  static constexpr const char* kWriterProfile = kRecordSummaryWriterProfile;
  static constexpr const char* kReaderProfile = kRecordSummaryReaderProfile;
  static constexpr bool kKeyed = false;
  static constexpr bool kRobotPartitioned = false;
  static RobotId KeyOf(const msg::RecordSummary&) { return 0; }
};

// The plant's forwarded answers (plant -> recorder): not keyed, not partitioned (one writer, the
// plant's; each answer inside names its robot).
template <>
struct TopicTraits<msg::AnswerBatch> {
  using PubSubType = CheckedPubSubType<msg::AnswerBatchPubSubType>;
  static constexpr const char* kTopic = kAnswersTopic;
  static constexpr const char* kWriterProfile = kAnswersWriterProfile;
  static constexpr const char* kReaderProfile = kAnswersReaderProfile;
  static constexpr bool kKeyed = false;
  static constexpr bool kRobotPartitioned = false;
  static RobotId KeyOf(const msg::AnswerBatch&) { return 0; }
};

// A robot's motor board: best effort, latest per robot (the control profiles), in the robot's
// partition like everything else a robot publishes.
template <>
struct TopicTraits<msg::DriverStatus> {
  using PubSubType = CheckedPubSubType<msg::DriverStatusPubSubType>;
  static constexpr const char* kTopic = kDriverStatusTopic;
  static constexpr const char* kWriterProfile = kControlWriterProfile;
  static constexpr const char* kReaderProfile = kControlReaderProfile;
  static constexpr bool kKeyed = true;
  static constexpr bool kRobotPartitioned = true;
  static RobotId KeyOf(const msg::DriverStatus& sample) { return sample.robot_id(); }
};

}  // namespace convoy::dds
