#pragma once
// convoy-mocap: the motion-capture bridge (docs/mocap.md). It takes rigid-body poses from a
// ROS 2 motion-capture driver (geometry_msgs/PoseStamped on the DDS topics rt/<topic>, type
// geometry_msgs::msg::dds_::PoseStamped_, no ROS installation needed) and/or from convoy-mocap/1
// UDP datagrams, and publishes each body's robot's pose on convoy/pose as the participant
// "convoy-mocap" (a robot file's pose_source), with applied_tau_known false. What is valid, and
// when a body is lost: convoy/mocap/mocap_core.hpp. Latency (receive time - stamp) is logged.
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>

#include "convoy/mocap/mocap_core.hpp"
#include "convoy/scenario/mocap_file.hpp"

namespace convoy::mocap_app {

struct MocapAppConfig {
  scenario::MocapFile mocap;
  std::uint32_t domain_id = 0;
  std::string profiles_file;          // empty: dds::ResolveProfilesFile's default
  std::string participant_profile;    // empty: convoy_default
  std::string discovery_server;       // "host:port", or empty
  std::string keystore;               // empty: plain DDS
  bool host_local_user_data = false;  // --host-local (dds::ParticipantConfig)
  std::optional<int> udp_port;        // instead of the file's udp.port (which must exist)
  int stats_period_ms = 5000;         // how often the latency line is logged

  // Throws std::invalid_argument naming what is wrong.
  void Validate() const;
};

// The pure core's configuration of a mocap file.
mocap::CoreConfig CoreConfigOf(const scenario::MocapFile& file);

class MocapApp {
 public:
  explicit MocapApp(MocapAppConfig config);  // validates
  // Joins DDS, opens the inputs and bridges until *stop; returns 0, or 1 when DDS or the UDP
  // socket could not be set up (the cause on stderr). Its last stderr line gives the counts as
  // "convoy-mocap: stopping: key=value ...".
  int Run(const std::atomic<bool>& stop);

 private:
  MocapAppConfig config_;
};

}  // namespace convoy::mocap_app
