#pragma once
// DDS topic names and QoS profile names of the convoy wire contract (types: convoy.idl).
// The profiles are defined in deploy/dds/convoy_profiles.xml; each topic has one writer and
// one reader profile. Typed access (topic + profiles per message type): convoy/dds/traits.hpp.

namespace convoy::dds {

// ---- Topics (one per message type) ----
inline constexpr char kPoseTopic[] = "convoy/pose";                 // convoy::msg::Pose
inline constexpr char kPoseFrameTopic[] = "convoy/pose_frame";      // convoy::msg::PoseFrame
inline constexpr char kTorquesTopic[] = "convoy/torques";           // convoy::msg::WheelTorques
inline constexpr char kAssignmentTopic[] = "convoy/assignment";     // convoy::msg::Assignment
inline constexpr char kStatusTopic[] = "convoy/status";             // convoy::msg::AgentStatus
inline constexpr char kCommandTopic[] = "convoy/command";           // convoy::msg::Command
inline constexpr char kEventTopic[] = "convoy/event";               // convoy::msg::RunEvent
inline constexpr char kPlantStatusTopic[] = "convoy/plant_status";  // convoy::msg::PlantStatus
inline constexpr char kRecordSummaryTopic[] =
    "convoy/record_summary";                                          // convoy::msg::RecordSummary
inline constexpr char kDriverStatusTopic[] = "convoy/driver_status";  // convoy::msg::DriverStatus
inline constexpr char kAnswersTopic[] = "convoy/answers";             // convoy::msg::AnswerBatch

// ---- Per-robot partitions ----
// The per-robot streams an agent publishes (WheelTorques, AgentStatus) go out in the partition
// of their robot, "robot_<id>" (RobotPartition in traits.hpp); their readers subscribe to
// kAnyRobotPartition and accept a robot's sample only from a writer in that robot's partition.
// DDS Security permissions act on topics and partitions: a permissions document that lets agent
// N publish torques and status only in "robot_N" is what makes robot N's stream its agent's
// alone (security/convoy_security.py writes them).
inline constexpr char kRobotPartitionPrefix[] = "robot_";
inline constexpr char kAnyRobotPartition[] = "robot_*";

// ---- Participant profiles ----
// SIMPLE discovery, built-in transports (SHM + UDPv4).
inline constexpr char kDefaultParticipantProfile[] = "convoy_default";
// SIMPLE discovery, UDPv4 only: network-namespace tests (SHM crosses namespaces).
inline constexpr char kUdpOnlyParticipantProfile[] = "convoy_udp_only";
// Client of a discovery server at 127.0.0.1:11811 (server id 0), built-in transports.
inline constexpr char kDiscoveryClientParticipantProfile[] = "convoy_discovery_client";
// The same, UDPv4 only.
inline constexpr char kDiscoveryClientUdpOnlyParticipantProfile[] =
    "convoy_discovery_client_udp_only";
// SIMPLE discovery announced by unicast to a list of hosts, UDPv4 only: secured launches across
// hosts (no discovery server: Fast DDS 2.9.1 cannot secure one). Not in the shipped profiles
// file: `convoy launch` writes it, with the hosts' addresses, into a copy of that file
// (launcher::InitialPeersProfiles).
inline constexpr char kInitialPeersParticipantProfile[] = "convoy_initial_peers";

// ---- Endpoint profiles ----
// Pose, plant status, wheel torques: best effort, volatile, keep-last 1 per robot.
inline constexpr char kControlWriterProfile[] = "convoy_control_writer";
inline constexpr char kControlReaderProfile[] = "convoy_control_reader";
// The plant's pose frames: best effort, volatile; the reader keeps the newest frame (one
// allocated up front), the writer the last 4 (data sharing reads them in its pool).
inline constexpr char kPoseFrameWriterProfile[] = "convoy_pose_frame_writer";
inline constexpr char kPoseFrameReaderProfile[] = "convoy_pose_frame_reader";
// Wheel torques: the agents write them with the control profiles (best effort, keep-last 1 per
// robot), to the plant (and a robot's convoy-driver) alone: the lockstep loop never waits on a
// repair. The record gets them from the plant (AnswerBatch below), not from every agent again.
//
// The plant's AnswerBatch to the recorder: reliable, transient-local, keep-last
// kAnswersHistoryDepth batches (about 1.3 s of a run at the plant's 20 ms batching: a recorder
// that matches late, or falls behind, still gets them).
inline constexpr char kAnswersWriterProfile[] = "convoy_answers_writer";
inline constexpr char kAnswersReaderProfile[] = "convoy_answers_reader";
// The plant's ROS 2-visible mirrors (rt/convoy/robot_<id>/pose and /reference,
// geometry_msgs/PoseStamped, about 30 Hz): reliable, volatile, keep-last 1, so that ROS 2
// subscribers of the default (reliable) and of the sensor-data (best-effort) QoS both match;
// keep-last never blocks the plant's write.
inline constexpr char kRos2MirrorWriterProfile[] = "convoy_ros2_mirror_writer";
inline constexpr int kAnswersHistoryDepth = 64;
// Assignments: reliable, transient-local, keep-last 1 per robot, EXCLUSIVE ownership (the
// writer's strength is set in code: kPrimaryAssignmentStrength, kStandbyAssignmentStrength) and
// MANUAL_BY_TOPIC writer liveliness with lease kAssignmentLivelinessLeaseMs (the supervisor
// asserts it): a dead supervisor's writer loses ownership of every robot within the lease.
inline constexpr char kAssignmentWriterProfile[] = "convoy_assignment_writer";
inline constexpr char kAssignmentReaderProfile[] = "convoy_assignment_reader";
inline constexpr int kAssignmentLivelinessLeaseMs = 500;
inline constexpr unsigned kPrimaryAssignmentStrength = 100;
inline constexpr unsigned kStandbyAssignmentStrength = 50;
// The recorder's RecordSummary (not keyed: keep-last 1): reliable, transient-local, shared
// ownership, so that a plant that matches late still gets it.
inline constexpr char kRecordSummaryWriterProfile[] = "convoy_record_summary_writer";
inline constexpr char kRecordSummaryReaderProfile[] = "convoy_record_summary_reader";
// Agent status: reliable, keep-last 4 per robot, MANUAL_BY_TOPIC liveliness (lease
// kStatusLivelinessLeaseMs), deadline kStatusDeadlineMs per robot.
inline constexpr char kStatusWriterProfile[] = "convoy_status_writer";
inline constexpr char kStatusReaderProfile[] = "convoy_status_reader";
// Commands (convoy ctl): reliable, volatile, keep-last 32 (not keyed).
inline constexpr char kCommandWriterProfile[] = "convoy_command_writer";
inline constexpr char kCommandReaderProfile[] = "convoy_command_reader";

// Run events: reliable, transient-local, keep-last 4096 (not keyed): a late joiner (the plant
// writing the summary) still gets every event.
inline constexpr char kEventWriterProfile[] = "convoy_event_writer";
inline constexpr char kEventReaderProfile[] = "convoy_event_reader";

// RunEvent kinds: domain::EventKind (convoy/domain/enums.hpp), sent as their text.

// Values the status profiles use (checked against the XML by tests/dds). An agent must call
// Writer::AssertLiveliness() (or write a status) more often than the lease, e.g. every
// kStatusLivelinessLeaseMs / 3, and write each robot's status at least every deadline.
inline constexpr int kStatusLivelinessLeaseMs = 500;
inline constexpr int kStatusDeadlineMs = 1000;

}  // namespace convoy::dds
