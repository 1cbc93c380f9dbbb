#pragma once
// Wire messages <-> plain structs, in one tested place (docs/architecture.md). Incoming
// samples are validated here: FromMsg returns nothing and says why for a sample that must not
// reach a controller (NaN, unknown enum value, non-increasing waypoints, d* <= |amplitude|).
#include <cstdint>
#include <optional>
#include <string>

#include "convoy/domain/assignment.hpp"
#include "convoy/control/trajectory.hpp"
#include "convoy/control/types.hpp"
#include "convoy/msg/convoy.h"

namespace convoy::convert {

msg::RobotRole ToMsg(domain::Role role);
// An out-of-range wire value (a corrupt or newer sender) maps to nothing.
std::optional<domain::Role> FromMsg(msg::RobotRole role);

msg::ControllerStepStatus ToMsg(control::StepStatus status);

msg::FormationReference ToMsg(const control::FormationReference& reference);
std::optional<control::FormationReference> FromMsg(const msg::FormationReference& reference,
                                                   std::string* why);

// Throws std::invalid_argument for more than msg::MAX_WAYPOINTS waypoints (setup time only).
msg::LeaderTrajectory ToMsg(const control::Trajectory& trajectory);
std::optional<control::Trajectory> FromMsg(const msg::LeaderTrajectory& trajectory,
                                           std::string* why);

// Throws std::invalid_argument for a trajectory that does not fit the wire type.
msg::Assignment ToMsg(int robot_id, const domain::Assignment& assignment,
                      std::int64_t time_origin_ns);
// Only the members the role uses are validated (a follower's trajectory is ignored).
std::optional<domain::Assignment> FromMsg(const msg::Assignment& assignment, std::string* why);

}  // namespace convoy::convert
