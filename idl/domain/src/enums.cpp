#include "convoy/domain/enums.hpp"

namespace convoy::domain {
namespace {

// The inverse of a ToString over every value of an enum.
template <class Enum, std::size_t N>
std::optional<Enum> FromText(std::string_view text, const std::array<Enum, N>& all) {
  for (Enum value : all) {
    if (text == ToString(value)) return value;
  }
  return std::nullopt;
}

}  // namespace

const char* ToString(Role role) {
  switch (role) {
    case Role::kLeader:
      return "leader";
    case Role::kFollower:
      return "follower";
    case Role::kOut:
      return "out";
  }
  return "unknown";
}

std::optional<Role> RoleFromString(std::string_view text) { return FromText(text, kAllRoles); }

const char* ToString(AgentMode mode) {
  switch (mode) {
    case AgentMode::kRunning:
      return "running";
    case AgentMode::kSafeStop:
      return "safe_stop";
    case AgentMode::kWaitingAssignment:
      return "waiting_assignment";
  }
  return "unknown";
}

std::optional<AgentMode> AgentModeFromString(std::string_view text) {
  return FromText(text, kAllAgentModes);
}

const char* StepStatusText(std::optional<control::StepStatus> status) {
  return status ? control::ToString(*status) : "not_run";
}

bool StepStatusFromText(std::string_view text, std::optional<control::StepStatus>& status) {
  if (text == StepStatusText(std::nullopt)) {
    status.reset();
    return true;
  }
  for (control::StepStatus value : kAllStepStatuses) {
    if (text == control::ToString(value)) {
      status = value;
      return true;
    }
  }
  return false;
}

const char* ToString(EventKind kind) {
  switch (kind) {
    case EventKind::kRobotLost:
      return "robot_lost";
    case EventKind::kRobotRejoined:
      return "robot_rejoined";
    case EventKind::kRechained:
      return "rechained";
    case EventKind::kCommand:
      return "command";
    case EventKind::kCommandRejected:
      return "command_rejected";
    case EventKind::kSafeStop:
      return "safe_stop";
    case EventKind::kSafeStopLeft:
      return "safe_stop_left";
    case EventKind::kDeadlineMiss:
      return "deadline_miss";
    case EventKind::kPlantStopped:
      return "plant_stopped";
    case EventKind::kLockstepStats:
      return "lockstep_stats";
    case EventKind::kRealtimeStats:
      return "realtime_stats";
    case EventKind::kRecordingUnreported:
      return "recording_unreported";
    case EventKind::kRecordSummaryRejected:
      return "record_summary_rejected";
    case EventKind::kProcessDied:
      return "process_died";
    case EventKind::kRecorderDied:
      return "recorder_died";
    case EventKind::kFaultKill:
      return "fault_kill";
    case EventKind::kFaultStop:
      return "fault_stop";
    case EventKind::kFaultContinue:
      return "fault_continue";
    case EventKind::kFaultRestart:
      return "fault_restart";
    case EventKind::kFaultLost:
      return "fault_lost";
    case EventKind::kFaultRejoin:
      return "fault_rejoin";
    case EventKind::kSupervisorStall:
      return "supervisor_stall";
    case EventKind::kSupervisorTakeover:
      return "supervisor_takeover";
    case EventKind::kAssignmentResent:
      return "assignment_resent";
    case EventKind::kConvoyAdmitted:
      return "convoy_admitted";
    case EventKind::kDiverged:
      return "diverged";
    case EventKind::kPlantStall:
      return "plant_stall";
    case EventKind::kTorqueTimeout:
      return "torque_timeout";
    case EventKind::kIoError:
      return "io_error";
    case EventKind::kFaultPartition:
      return "fault_partition";
    case EventKind::kFaultHeal:
      return "fault_heal";
    case EventKind::kFaultLoss:
      return "fault_loss";
    case EventKind::kFaultHostDown:
      return "fault_host_down";
    case EventKind::kFaultHostUp:
      return "fault_host_up";
    case EventKind::kFaultsApplied:
      return "faults_applied";
    case EventKind::kAdmissionTimeout:
      return "admission_timeout";
  }
  return "unknown";
}

std::optional<EventKind> EventKindFromString(std::string_view text) {
  return FromText(text, kAllEventKinds);
}

}  // namespace convoy::domain
