#pragma once
// Typed DataWriter of one convoy message type T on a Participant, with a named QoS profile.
// Construction throws std::runtime_error with context; Write() and AssertLiveliness() are
// hot-path safe: no throw, no allocation of their own, a bool result.
#include <chrono>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fastdds/dds/common/InstanceHandle.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>

#include "convoy/dds/endpoint.hpp"
#include "convoy/dds/participant.hpp"
#include "convoy/dds/return_code.hpp"
#include "convoy/dds/traits.hpp"
#include "convoy/dds/wait.hpp"

namespace convoy::dds {

// What a writer sets in code on top of its profile.
struct WriterOptions {
  // EXCLUSIVE ownership (the profile must say so, else construction throws): this writer's
  // strength; of the alive writers of an instance, readers take the strongest one's samples.
  std::optional<std::uint32_t> ownership_strength;
  // Types with per-robot partitions (TopicTraits<T>::kRobotPartitioned: torques, status): the
  // robots this writer publishes for (an agent: its own), required; its samples go out in their
  // partitions and readers refuse its samples of any other robot. Other types: must be empty.
  std::vector<RobotId> robot_ids;
};

// The options of a writer of a per-robot stream for `robot_ids`.
inline WriterOptions ForRobots(std::vector<RobotId> robot_ids) {
  WriterOptions options;
  options.robot_ids = std::move(robot_ids);
  return options;
}

namespace detail {
// The partitions of `options.robot_ids` for a writer of `topic_name`. Throws
// std::runtime_error if a partitioned type has no robot ids or another type has some.
inline std::vector<std::string> WriterPartitions(bool robot_partitioned,
                                                 const std::string& topic_name,
                                                 const WriterOptions& options) {
  if (robot_partitioned && options.robot_ids.empty()) {
    throw std::runtime_error("creating writer for topic '" + topic_name +
                             "': it publishes per-robot samples, give the robots it writes "
                             "for (WriterOptions::robot_ids)");
  }
  if (!robot_partitioned && !options.robot_ids.empty()) {
    throw std::runtime_error("creating writer for topic '" + topic_name +
                             "': robot_ids apply only to per-robot topics (torques, status)");
  }
  std::vector<std::string> partitions;
  for (const RobotId id : options.robot_ids) partitions.push_back(RobotPartition(id));
  return partitions;
}
}  // namespace detail

template <typename T>
class Writer {
 public:
  using Traits = TopicTraits<T>;

  // The topic and profile of TopicTraits<T> (e.g. "convoy/pose", "convoy_control_writer").
  explicit Writer(Participant& participant)
      : Writer(participant, Traits::kTopic, Traits::kWriterProfile) {}
  Writer(Participant& participant, const WriterOptions& options)
      : Writer(participant, Traits::kTopic, Traits::kWriterProfile, options) {}

  Writer(Participant& participant, const std::string& topic_name, const std::string& qos_profile,
         const WriterOptions& options = {})
      : participant_(participant), topic_name_(topic_name), qos_profile_(qos_profile) {
    eprosima::fastdds::dds::Topic& topic = participant_.TopicFor(
        topic_name_, eprosima::fastdds::dds::TypeSupport(new typename Traits::PubSubType()));
    writer_ = detail::CreateDataWriter(
        participant_, topic, qos_profile_, options.ownership_strength,
        detail::WriterPartitions(Traits::kRobotPartitioned, topic_name_, options), nullptr,
        /*robot_filtered_readers=*/Traits::kKeyed && !Traits::kRobotPartitioned);
    participant_.AttachEndpoint();
  }

  ~Writer() {
    detail::DeleteDataWriter(participant_, writer_);
    participant_.DetachEndpoint();
  }

  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  Writer(Writer&&) = delete;
  Writer& operator=(Writer&&) = delete;

  // Publishes one sample (for keyed types: of the instance of its key). False if Fast DDS
  // refused it (e.g. resource limits); never blocks beyond what the profile allows (best
  // effort and keep-last never block on readers).
  bool Write(const T& sample) {
    // DataWriter::write takes a non-const pointer but does not modify the sample.
    return writer_->write(const_cast<T*>(&sample), eprosima::fastdds::dds::HANDLE_NIL) ==
           ReturnCode::RETCODE_OK;
  }

  // MANUAL_BY_TOPIC / MANUAL_BY_PARTICIPANT liveliness: "this writer is alive". Writing a
  // sample asserts it too. False if Fast DDS refused (e.g. AUTOMATIC liveliness).
  bool AssertLiveliness() { return writer_->assert_liveliness() == ReturnCode::RETCODE_OK; }

  // Reliable writers: waits until every matched reader acknowledged every sample written, at
  // most `timeout`. True when they did (also when no reader is matched).
  bool WaitForAcknowledgments(std::chrono::milliseconds timeout) {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
    const eprosima::fastrtps::Duration_t duration(static_cast<std::int32_t>(ns / 1000000000),
                                                  static_cast<std::uint32_t>(ns % 1000000000));
    return writer_->wait_for_acknowledgments(duration) == ReturnCode::RETCODE_OK;
  }

  int MatchedCount() const { return detail::MatchedReaderCount(*writer_); }
  bool WaitForMatched(int reader_count, std::chrono::milliseconds timeout) const {
    return dds::WaitForMatched(*this, reader_count, timeout);
  }

  const std::string& topic_name() const { return topic_name_; }
  const std::string& qos_profile() const { return qos_profile_; }
  // The writer's handle as readers see it (SampleMeta::publication_handle,
  // LivelinessChange::writer).
  eprosima::fastdds::dds::InstanceHandle_t handle() const { return writer_->get_instance_handle(); }
  eprosima::fastdds::dds::DataWriter& native() { return *writer_; }

 private:
  Participant& participant_;
  std::string topic_name_;
  std::string qos_profile_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

}  // namespace convoy::dds
