#include "convoy/dds/endpoint.hpp"

#include <atomic>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "convoy/dds/return_code.hpp"
#include "convoy/dds/robot_id_filter.hpp"

namespace convoy::dds::detail {

namespace fdds = eprosima::fastdds::dds;

namespace {

std::string EndpointContext(const char* kind, const std::string& topic_name,
                            const std::string& qos_profile) {
  return std::string("creating ") + kind + " for topic '" + topic_name + "' with profile '" +
         qos_profile + "'";
}

}  // namespace

fdds::DataWriter* CreateDataWriter(Participant& participant, fdds::Topic& topic,
                                   const std::string& qos_profile,
                                   std::optional<std::uint32_t> ownership_strength,
                                   const std::vector<std::string>& partitions,
                                   fdds::DataWriterListener* matched_listener,
                                   bool robot_filtered_readers) {
  const std::string context = EndpointContext("writer", topic.get_name(), qos_profile);
  fdds::DataWriterQos qos;
  fdds::Publisher* publisher = nullptr;
  try {
    publisher = &participant.PublisherFor(partitions);
  } catch (const std::runtime_error& error) {
    throw std::runtime_error(context + ": " + error.what());
  }
  if (publisher->get_datawriter_qos_from_profile(qos_profile, qos) != ReturnCode::RETCODE_OK) {
    throw std::runtime_error(context +
                             ": no such data_writer profile (was the profiles file loaded?)");
  }
  if (robot_filtered_readers) {
    // Grown one by one as filtered readers match.
    qos.writer_resource_limits().reader_filters_allocation.maximum = kMaxWriterSideFilters;
  }
  if (ownership_strength) {
    if (qos.ownership().kind != fdds::EXCLUSIVE_OWNERSHIP_QOS) {
      throw std::runtime_error(context + ": an ownership strength (" +
                               std::to_string(*ownership_strength) +
                               ") needs EXCLUSIVE ownership, the profile has SHARED");
    }
    qos.ownership_strength().value = *ownership_strength;
  }
  fdds::DataWriter* writer = publisher->create_datawriter(
      &topic, qos, matched_listener,
      matched_listener != nullptr ? fdds::StatusMask::publication_matched()
                                  : fdds::StatusMask::none());
  if (writer == nullptr) {
    throw std::runtime_error(context +
                             ": Fast DDS refused the QoS (inconsistent policies or "
                             "resource limits; with DDS Security: the permissions do not grant "
                             "publishing it; see its log)");
  }
  return writer;
}

void DeleteDataWriter(Participant& /*participant*/, fdds::DataWriter* writer) {
  if (writer == nullptr) return;
  const ReturnCode code =
      const_cast<fdds::Publisher*>(writer->get_publisher())->delete_datawriter(writer);
  if (code != ReturnCode::RETCODE_OK) {
    std::fprintf(stderr, "convoy::dds: deleting writer of topic '%s': %s\n",
                 writer->get_topic()->get_name().c_str(), ToString(code));
  }
}

fdds::ContentFilteredTopic* CreateRobotIdFilteredTopic(Participant& participant, fdds::Topic& topic,
                                                       const std::vector<RobotId>& robot_ids) {
  if (robot_ids.empty()) return nullptr;
  // Names of ContentFilteredTopics are local to the participant but must be unique in it.
  static std::atomic<uint64_t> filtered_topic_count = 0;
  const std::string name = topic.get_name() + "/robots/" + std::to_string(++filtered_topic_count);
  fdds::ContentFilteredTopic* filtered = participant.native().create_contentfilteredtopic(
      name, &topic, RobotIdFilterExpression(robot_ids.size()), RobotIdFilterParameters(robot_ids),
      kRobotIdFilterClass);
  if (filtered == nullptr) {
    throw std::runtime_error("creating the robot-id filter (" + std::to_string(robot_ids.size()) +
                             " robots) on topic '" + topic.get_name() +
                             "': Fast DDS refused it (see its log)");
  }
  return filtered;
}

void DeleteFilteredTopic(Participant& participant, fdds::ContentFilteredTopic* filtered_topic) {
  if (filtered_topic == nullptr) return;
  const ReturnCode code = participant.native().delete_contentfilteredtopic(filtered_topic);
  if (code != ReturnCode::RETCODE_OK) {
    std::fprintf(stderr, "convoy::dds: deleting content filtered topic '%s': %s\n",
                 filtered_topic->get_name().c_str(), ToString(code));
  }
}

fdds::DataReader* CreateDataReader(Participant& participant, fdds::TopicDescription& topic,
                                   const std::string& qos_profile,
                                   fdds::DataReaderListener* listener,
                                   const std::vector<std::string>& partitions) {
  const std::string context = EndpointContext("reader", topic.get_name(), qos_profile);
  fdds::DataReaderQos qos;
  fdds::Subscriber* subscriber = nullptr;
  try {
    subscriber = &participant.SubscriberFor(partitions);
  } catch (const std::runtime_error& error) {
    throw std::runtime_error(context + ": " + error.what());
  }
  if (subscriber->get_datareader_qos_from_profile(qos_profile, qos) != ReturnCode::RETCODE_OK) {
    throw std::runtime_error(context +
                             ": no such data_reader profile (was the profiles file loaded?)");
  }
  fdds::StatusMask mask = fdds::StatusMask::data_available();
  mask << fdds::StatusMask::liveliness_changed() << fdds::StatusMask::requested_deadline_missed();
  fdds::DataReader* reader = subscriber->create_datareader(&topic, qos, listener, mask);
  if (reader == nullptr) {
    throw std::runtime_error(context +
                             ": Fast DDS refused the QoS (inconsistent policies or "
                             "resource limits; with DDS Security: the permissions do not grant "
                             "subscribing to it; see its log)");
  }
  return reader;
}

void DeleteDataReader(Participant& /*participant*/, fdds::DataReader* reader) {
  if (reader == nullptr) return;
  // No more callbacks into an owner that is being destroyed.
  const ReturnCode listener_code = reader->set_listener(nullptr);
  const ReturnCode delete_code =
      const_cast<fdds::Subscriber*>(reader->get_subscriber())->delete_datareader(reader);
  if (listener_code != ReturnCode::RETCODE_OK || delete_code != ReturnCode::RETCODE_OK) {
    std::fprintf(stderr, "convoy::dds: deleting a reader: set_listener %s, delete %s\n",
                 ToString(listener_code), ToString(delete_code));
  }
}

int MatchedReaderCount(fdds::DataWriter& writer) {
  fdds::PublicationMatchedStatus status;
  if (writer.get_publication_matched_status(status) != ReturnCode::RETCODE_OK) return -1;
  return status.current_count;
}

int MatchedWriterCount(fdds::DataReader& reader) {
  fdds::SubscriptionMatchedStatus status;
  if (reader.get_subscription_matched_status(status) != ReturnCode::RETCODE_OK) return -1;
  return status.current_count;
}

}  // namespace convoy::dds::detail
