#pragma once
// The untyped part of Writer<T> / Reader<T>: creation from a named QoS profile with every
// ReturnCode checked, deletion, matched counts. Used by writer.hpp and reader.hpp.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>

#include "convoy/dds/participant.hpp"
#include "convoy/dds/traits.hpp"

namespace convoy::dds {

namespace detail {

// Throws std::runtime_error("creating writer for topic X with profile Y: ..."), also when an
// `ownership_strength` is given for a profile without EXCLUSIVE ownership. A non-empty
// `partitions` puts the writer on the participant's publisher of those partitions. A
// `matched_listener` gets on_publication_matched from the writer's creation on (set later, it
// could miss a reader matched at once); it must outlive the writer. `robot_filtered_readers`
// (a type whose readers may filter by robot id, Reader::Options::only_robot_ids): the writer
// keeps the filters of up to kMaxWriterSideFilters readers.
eprosima::fastdds::dds::DataWriter* CreateDataWriter(
    Participant& participant, eprosima::fastdds::dds::Topic& topic, const std::string& qos_profile,
    std::optional<std::uint32_t> ownership_strength = std::nullopt,
    const std::vector<std::string>& partitions = {},
    eprosima::fastdds::dds::DataWriterListener* matched_listener = nullptr,
    bool robot_filtered_readers = false);
// Writer-side content filters kept per writer (robot_filtered_readers): the scenario's robot
// limit, one filtered pose reader per agent. Fast DDS 2.9 keeps 32 by default and sends every
// sample unfiltered to the readers beyond (ReaderFilterCollection::update_reader): at N = 100
// the plant's pose writer sent 68 agents all 100 poses of every tick.
inline constexpr std::size_t kMaxWriterSideFilters = 1024;
// Logs (never throws): used from destructors.
void DeleteDataWriter(Participant& participant, eprosima::fastdds::dds::DataWriter* writer);

// A ContentFilteredTopic on `topic` keeping the samples of `robot_ids` (robot_id_filter.hpp);
// nullptr if `robot_ids` is empty (no filter). Throws std::runtime_error.
eprosima::fastdds::dds::ContentFilteredTopic* CreateRobotIdFilteredTopic(
    Participant& participant, eprosima::fastdds::dds::Topic& topic,
    const std::vector<RobotId>& robot_ids);
void DeleteFilteredTopic(Participant& participant,
                         eprosima::fastdds::dds::ContentFilteredTopic* filtered_topic);

// Throws std::runtime_error("creating reader for topic X with profile Y: ..."). A non-empty
// `partitions` puts the reader on the participant's subscriber of those partitions.
eprosima::fastdds::dds::DataReader* CreateDataReader(
    Participant& participant, eprosima::fastdds::dds::TopicDescription& topic,
    const std::string& qos_profile, eprosima::fastdds::dds::DataReaderListener* listener,
    const std::vector<std::string>& partitions = {});
void DeleteDataReader(Participant& participant, eprosima::fastdds::dds::DataReader* reader);

// Current matched counts; -1 if Fast DDS refuses to tell.
int MatchedReaderCount(eprosima::fastdds::dds::DataWriter& writer);
int MatchedWriterCount(eprosima::fastdds::dds::DataReader& reader);

}  // namespace detail
}  // namespace convoy::dds
