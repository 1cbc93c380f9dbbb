#pragma once
// Run-record messages (record.proto) <-> domain structs, in one tested place beside the wire
// conversions (convoy/convert/wire.hpp).
#include <optional>

#include "convoy/domain/robot_tick.hpp"
#include "convoy/domain/run_event.hpp"
#include "record/record.pb.h"

namespace convoy::convert {

record::proto::Role ToProto(domain::Role role);
// ROLE_UNSPECIFIED and out-of-range values map to nothing.
std::optional<domain::Role> FromProto(record::proto::Role role);

// No status (no controller step ran) is STEP_STATUS_UNSPECIFIED.
record::proto::StepStatus ToProto(std::optional<control::StepStatus> status);
// False for an out-of-range value; STEP_STATUS_UNSPECIFIED gives no status.
bool FromProto(record::proto::StepStatus value, std::optional<control::StepStatus>& status);

void ToProto(const domain::RobotTick& tick, record::proto::RobotTick* out);
// t_s is the enclosing Tick's. Empty for an unknown role or status.
std::optional<domain::RobotTick> FromProto(const record::proto::RobotTick& tick, double t_s);

void ToProto(const domain::RunEvent& event, record::proto::Event* out);

}  // namespace convoy::convert
