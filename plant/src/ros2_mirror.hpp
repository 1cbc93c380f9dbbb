#pragma once
// The plant's ROS 2-visible mirrors (scenario dds.ros2_names): per robot, its true pose and its
// reference pose as geometry_msgs/PoseStamped on the DDS topics ROS 2 maps its topics to,
//   rt/convoy/robot_<id>/pose        ROS 2 topic /convoy/robot_<id>/pose
//   rt/convoy/robot_<id>/reference   ROS 2 topic /convoy/robot_<id>/reference
// type geometry_msgs::msg::dds_::PoseStamped_ (idl/ros2), plain CDR, default partition, so that
// `ros2 topic echo` and RViz show them without a ROS installation on this side. The header's
// stamp is the run's sim time, frame_id "world"; the orientation is the yaw about z. Reliable
// and volatile, keep-last 1 (convoy_ros2_mirror_writer): it matches ROS 2 subscribers of the
// default (reliable) and the sensor-data (best-effort) QoS alike, and never blocks the plant.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "convoy/control/types.hpp"
#include "convoy/dds/participant.hpp"

namespace convoy::plant_app {

inline constexpr char kRos2MirrorFrame[] = "world";
// At most this often per robot (every ceil(1 / (rate * step)) ticks): what a viewer needs.
inline constexpr double kRos2MirrorRateHz = 30.0;

// "rt/convoy/robot_<id>/pose" or ".../reference".
std::string Ros2MirrorTopic(int robot_id, const char* what);

class Ros2Mirror {
 public:
  // One pose and one reference writer per robot. Throws std::runtime_error with context.
  // `matched` (optional, must outlive the mirror) counts the subscriptions matched, summed over
  // the writers; it is updated from DDS threads as ROS 2 nodes come and go.
  Ros2Mirror(dds::Participant& participant, const std::vector<int>& robot_ids,
             std::atomic<int>* matched = nullptr);
  ~Ros2Mirror();
  Ros2Mirror(const Ros2Mirror&) = delete;
  Ros2Mirror& operator=(const Ros2Mirror&) = delete;

  // Robot `index` (in the constructor's order) at sim time stamp_ns: q = (x_m, y_m, theta_rad).
  void PublishPose(std::size_t index, std::int64_t stamp_ns, const control::Vec3& q);
  void PublishReference(std::size_t index, std::int64_t stamp_ns, const control::Vec3& q);
  std::uint64_t write_failures() const { return write_failures_; }

 private:
  class Writer;
  dds::Participant& participant_;
  std::vector<std::unique_ptr<Writer>> poses_, references_;
  std::uint64_t write_failures_ = 0;
};

}  // namespace convoy::plant_app
