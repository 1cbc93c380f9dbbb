#pragma once
// A content filter class that keeps the samples of a set of robots, for the per-robot topics
// (Pose, WheelTorques, Assignment, AgentStatus), so that an agent receives its own pose and
// its leader's rather than all N. It reads robot_id straight from the serialized sample (the
// first member of those types, see convoy.idl), so it needs no TypeObject: Fast DDS's SQL filter
// does, and fastddsgen's -typeobject code costs ~20 us per message construction.
// Every convoy::dds::Participant registers it, so writers filter on their side where they can.
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>

#include "convoy/dds/traits.hpp"

namespace convoy::dds {

inline constexpr char kRobotIdFilterClass[] = "CONVOY_ROBOT_ID";

// Registers kRobotIdFilterClass on `participant` (setup; throws on failure).
void RegisterRobotIdFilter(eprosima::fastdds::dds::DomainParticipant& participant);

// The filter expression (informative only) and parameters for a set of robots.
std::string RobotIdFilterExpression(size_t robot_count);
std::vector<std::string> RobotIdFilterParameters(const std::vector<RobotId>& robot_ids);

}  // namespace convoy::dds
