#pragma once
// Wire messages (convoy.idl) <-> domain structs, in one tested place (docs/architecture.md).
// Incoming samples are validated here: FromMsg returns nothing and says why for a sample that
// must not reach a controller or a summary (NaN, unknown enum value or event kind,
// non-increasing waypoints, d* <= |amplitude|, robots the scenario does not have).
#include <cstdint>
#include <optional>
#include <set>
#include <string>

#include "convoy/control/trajectory.hpp"
#include "convoy/control/types.hpp"
#include "convoy/domain/assignment.hpp"
#include "convoy/domain/recording.hpp"
#include "convoy/domain/run_event.hpp"
#include "convoy/domain/torque_answer.hpp"
#include "convoy/msg/convoy.h"

namespace convoy::convert {

msg::RobotRole ToMsg(domain::Role role);
// An out-of-range wire value (a corrupt or newer sender) maps to nothing.
std::optional<domain::Role> FromMsg(msg::RobotRole role);

msg::AgentMode ToMsg(domain::AgentMode mode);
std::optional<domain::AgentMode> FromMsg(msg::AgentMode mode);

// No status (no controller step ran) is STEP_NOT_RUN.
msg::ControllerStepStatus ToMsg(std::optional<control::StepStatus> status);
// False for an out-of-range wire value; STEP_NOT_RUN gives no status.
bool FromMsg(msg::ControllerStepStatus wire, std::optional<control::StepStatus>& status);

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

msg::WheelTorques ToMsg(const domain::TorqueAnswer& answer);
// Rejects non-finite torques, references, estimates or poses and unknown enum values: what
// the plant applies and the recorder records must be finite.
std::optional<domain::TorqueAnswer> FromMsg(const msg::WheelTorques& torques, std::string* why);

// stamp_ns is t_s in integer nanoseconds; kind and detail are cut to the wire's bounds (31 and
// 255 bytes).
msg::RunEvent ToMsg(const domain::RunEvent& event);
// Rejects a kind that domain::EventKind does not know.
std::optional<domain::RunEvent> FromMsg(const msg::RunEvent& event, std::string* why);

// At most msg::MAX_RECORDED_ROBOTS robots go on the wire (the rest is cut).
msg::RecordSummary ToMsg(const domain::RecordingSummary& recording);
// recorder = "convoy-record". Rejects negative counts, a robot listed twice, and a list that is
// not exactly `robot_ids` (the scenario's robots).
std::optional<domain::RecordingSummary> FromMsg(const msg::RecordSummary& summary,
                                                const std::set<int>& robot_ids, std::string* why);

}  // namespace convoy::convert
