#pragma once
// The motion-capture bridge's configuration (convoy-mocap, docs/mocap.md) as a plain struct,
// loaded from a protobuf text file (MocapFile in idl/scenario/scenario.proto;
// deploy/robots/mocap.pbtxt) and validated once, at load, with the scenario's errors
// ("<file>:<line>:<column>: <field.path>: expected X, got Y").
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "convoy/scenario/scenario.hpp"

namespace convoy::scenario {

inline constexpr char kMocapPoseSource[] = "convoy-mocap";  // its participant name
inline constexpr std::size_t kMaxMocapBodyNameChars = 64;
inline constexpr char kRos2TopicPrefix[] = "rt/";  // ROS 2 topic /a/b is the DDS topic rt/a/b

struct MocapBodyConfig {
  std::string name;  // 1..kMaxMocapBodyNameChars of [A-Za-z0-9_]
  int robot_id = 0;  // > 0
  // The DDS topic of its ROS 2 PoseStamped ("rt/vrpn_mocap/robot1/pose"); empty without a
  // ros2 block.
  std::string dds_topic;
};

struct MocapRos2Config {
  // The ROS 2 driver's ROS_DOMAIN_ID; none: the domain convoy-mocap publishes on (the dds
  // block's, or --domain).
  std::optional<int> domain_id;
};

struct MocapUdpConfig {
  std::string bind_address = "0.0.0.0";  // dotted IPv4
  int port = 0;                          // 1..65535
};

struct MocapFrameConfig {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

struct MocapFile {
  std::string source_path;
  DdsConfig dds;
  SecurityConfig security;
  std::optional<MocapRos2Config> ros2;  // none: no ROS 2 input
  std::optional<MocapUdpConfig> udp;    // none: no UDP input (at least one of the two)
  std::vector<MocapBodyConfig> bodies;  // 1..kMaxRobots, unique names and robot ids
  double max_tilt_rad = 0.35;
  double lost_after_ms = 100.0;
  double max_latency_ms = 100.0;
  MocapFrameConfig frame;
};

// "/vrpn_mocap/robot1/pose" -> "rt/vrpn_mocap/robot1/pose"; empty when `ros2_name` is not a
// valid ROS 2 topic name (tokens of [A-Za-z0-9_] not starting with a digit, separated by '/',
// no empty token, no "__"; a leading '/' optional, at most 200 characters).
std::string Ros2DdsTopic(std::string_view ros2_name);

// Reads, parses and validates a mocap config file; throws ScenarioError.
MocapFile LoadMocapFile(const std::filesystem::path& path);
MocapFile ParseMocapFile(std::string_view text, std::string_view source_name);

}  // namespace convoy::scenario
