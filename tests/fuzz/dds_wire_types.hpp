#pragma once
// The DDS sample types of idl/dds/convoy.idl that a convoy process receives from the network,
// in the order the first byte of a fuzz_dds_samples input selects them (byte % kWireTypeCount).
// FormationReference and LeaderTrajectory are members of Assignment and Command rather than
// topics; they have their own validators (convert::FromMsg), so they are selectable alone too.
// Shared by the harness (fuzz_dds_samples.cpp) and its seed writer (dds_seed_writer.cpp).
#include <array>
#include <cstdint>

namespace convoy::fuzz {

enum class WireType : std::uint8_t {
  kPose,                // a pose source (motion capture) -> agents
  kWheelTorques,        // agents -> plant (and a robot's driver)
  kAssignment,          // supervisor -> agents, plant, recorder, other supervisors
  kAgentStatus,         // agents -> supervisor, convoy ctl
  kCommand,             // convoy ctl -> supervisor
  kRunEvent,            // everyone -> plant, recorder, supervisor, launcher, convoy ctl
  kRecordSummary,       // recorder -> plant
  kPlantStatus,         // plant -> supervisor, recorder, launcher
  kFormationReference,  // (Assignment.formation, Command.formation)
  kLeaderTrajectory,    // (Assignment.trajectory)
  kAnswerBatch,         // plant -> recorder
  kPoseFrame,           // plant -> agents
};

inline constexpr std::array kAllWireTypes = {WireType::kPose,
                                             WireType::kWheelTorques,
                                             WireType::kAssignment,
                                             WireType::kAgentStatus,
                                             WireType::kCommand,
                                             WireType::kRunEvent,
                                             WireType::kRecordSummary,
                                             WireType::kPlantStatus,
                                             WireType::kFormationReference,
                                             WireType::kLeaderTrajectory,
                                             WireType::kAnswerBatch,
                                             WireType::kPoseFrame};
inline constexpr std::uint8_t kWireTypeCount = kAllWireTypes.size();

inline const char* ToString(WireType type) {
  switch (type) {
    case WireType::kPose:
      return "pose";
    case WireType::kWheelTorques:
      return "wheel_torques";
    case WireType::kAssignment:
      return "assignment";
    case WireType::kAgentStatus:
      return "agent_status";
    case WireType::kCommand:
      return "command";
    case WireType::kRunEvent:
      return "run_event";
    case WireType::kRecordSummary:
      return "record_summary";
    case WireType::kPlantStatus:
      return "plant_status";
    case WireType::kFormationReference:
      return "formation_reference";
    case WireType::kLeaderTrajectory:
      return "leader_trajectory";
    case WireType::kAnswerBatch:
      return "answer_batch";
    case WireType::kPoseFrame:
      return "pose_frame";
  }
  return "?";
}

}  // namespace convoy::fuzz
