#pragma once
// The convoy's enums, each with one string table: ToString and the matching *FromString. Their
// wire forms (msg::, convoy.idl) and record forms (record::proto::, record.proto) are converted
// in convoy/convert/; tests/domain checks every value of every enum in all its forms.
#include <array>
#include <optional>
#include <string_view>

#include "convoy/control/types.hpp"

namespace convoy::domain {

// A robot's role in the chain (the paper's Remark 1): the leader tracks q*(t), a follower keeps
// eta*(t) to its leader, an out robot (lost or removed) brakes to standstill and holds.
enum class Role { kLeader, kFollower, kOut };
inline constexpr std::array kAllRoles = {Role::kLeader, Role::kFollower, Role::kOut};
const char* ToString(Role role);
std::optional<Role> RoleFromString(std::string_view text);

// An agent's mode: running its control law, braking (its own or its leader's pose went stale),
// or waiting for its first valid assignment.
enum class AgentMode { kRunning, kSafeStop, kWaitingAssignment };
inline constexpr std::array kAllAgentModes = {AgentMode::kRunning, AgentMode::kSafeStop,
                                              AgentMode::kWaitingAssignment};
const char* ToString(AgentMode mode);
std::optional<AgentMode> AgentModeFromString(std::string_view text);

// A controller step's status; empty when no controller step ran (safe stop, no assignment).
// Text: control::ToString's, and "not_run" for none.
const char* StepStatusText(std::optional<control::StepStatus> status);
// False for a text that names no status (and not "not_run").
bool StepStatusFromText(std::string_view text, std::optional<control::StepStatus>& status);
inline constexpr std::array kAllStepStatuses = {
    control::StepStatus::kOk, control::StepStatus::kInvalidMeasurement,
    control::StepStatus::kDegenerateGeometry, control::StepStatus::kStepMismatch};

// What happened during a run (RunEvent.kind). On the wire and in records the kind is its text,
// so that a newer process's kinds stay readable; a kind this table does not know is rejected.
enum class EventKind {
  // supervisor
  kRobotLost,        // a robot's liveliness or status deadline was lost: re-chained out
  kRobotRejoined,    // a lost robot is back in the chain
  kRechained,        // a robot's leader or role changed because another one left or came back
  kCommand,          // an operator command (convoy ctl) was applied
  kCommandRejected,  // an operator command was refused (detail: why)
  kSupervisorStall,  // the supervisor found its own loop stalled; it waits a lease before judging
  kSupervisorTakeover,  // a standby supervisor took over from a primary that went silent
  kAssignmentResent,    // a robot's status lagged its assignment past a grace: written again
  kConvoyAdmitted,      // startup admission is over: from now on a silent robot is lost (a
                        // launch's plant steps past tick 0 only after it)
  // agents
  kSafeStop,      // an agent brakes: its own or its leader's pose went stale
  kSafeStopLeft,  // ... and drives again
  kDiverged,      // an agent's loop cannot hold (error past its bound, or wheels saturated
                  // with a growing disturbance estimate): it brakes and says so
  // plant
  kDeadlineMiss,   // a lockstep or real-time deadline passed without the robot's torques
  kPlantStopped,   // the plant was stopped before the scenario's end
  kLockstepStats,  // the lockstep loop's figures at the end (ticks/s, round trip, ...)
  kRealtimeStats,  // the real-time loop's figures at the end (real-time factor, ...)
  kPlantStall,     // the real-time plant's loop stalled; it resumed from now (detail: how long)
  kTorqueTimeout,  // no torques for a robot within the board timeout: its wheels get zero
  kIoError,        // a process could not write a run output (detail: file and errno text)
  kRecordingUnreported,    // no record summary from the recorder: summary.json has none
  kRecordSummaryRejected,  // the recorder's summary did not fit the scenario
  kAdmissionTimeout,       // no convoy_admitted within the plant's admission wait: it ran on
                           // (the supervisor's events and re-chainings reach no one: convoy
                           // launch fails the run)
  // launcher (convoy launch) and convoy sim
  kProcessDied,     // a process of the launch died (detail: which, and how)
  kRecorderDied,    // the recorder died: the plant stops waiting for its summary
  kFaultKill,       // a scripted fault killed an agent
  kFaultStop,       // ... stopped (SIGSTOP) one
  kFaultContinue,   // ... let a stopped one continue
  kFaultRestart,    // ... restarted a killed one
  kFaultLost,       // convoy sim: a scripted kill or stop took a robot out at once
  kFaultRejoin,     // convoy sim: a scripted restart or continue brought it back
  kFaultPartition,  // a scripted network fault cut hosts off from the others
  kFaultHeal,       // ... and healed it (also: packet loss ended)
  kFaultLoss,       // a scripted network fault started dropping packets at hosts
  kFaultHostDown,   // a scripted fault killed every process of a host
  kFaultHostUp,     // ... and started them again
  kFaultsApplied,   // the launcher applied every sim-time fault due by t_s: a lockstep plant
                    // holding at that tick (convoy-plant --hold-at-s) steps on
};
inline constexpr std::array kAllEventKinds = {EventKind::kRobotLost,
                                              EventKind::kRobotRejoined,
                                              EventKind::kRechained,
                                              EventKind::kCommand,
                                              EventKind::kCommandRejected,
                                              EventKind::kSupervisorStall,
                                              EventKind::kSupervisorTakeover,
                                              EventKind::kAssignmentResent,
                                              EventKind::kConvoyAdmitted,
                                              EventKind::kSafeStop,
                                              EventKind::kSafeStopLeft,
                                              EventKind::kDiverged,
                                              EventKind::kDeadlineMiss,
                                              EventKind::kPlantStopped,
                                              EventKind::kLockstepStats,
                                              EventKind::kRealtimeStats,
                                              EventKind::kPlantStall,
                                              EventKind::kTorqueTimeout,
                                              EventKind::kIoError,
                                              EventKind::kRecordingUnreported,
                                              EventKind::kRecordSummaryRejected,
                                              EventKind::kProcessDied,
                                              EventKind::kRecorderDied,
                                              EventKind::kFaultKill,
                                              EventKind::kFaultStop,
                                              EventKind::kFaultContinue,
                                              EventKind::kFaultRestart,
                                              EventKind::kFaultLost,
                                              EventKind::kFaultRejoin,
                                              EventKind::kFaultPartition,
                                              EventKind::kFaultHeal,
                                              EventKind::kFaultLoss,
                                              EventKind::kFaultHostDown,
                                              EventKind::kFaultHostUp,
                                              EventKind::kFaultsApplied,
                                              EventKind::kAdmissionTimeout};
const char* ToString(EventKind kind);
std::optional<EventKind> EventKindFromString(std::string_view text);

}  // namespace convoy::domain
