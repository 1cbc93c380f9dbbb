#pragma once
// The ROS 2 input of convoy-mocap: one DataReader per body on its ROS 2 topic's DDS topic
// (rt/<topic>), type geometry_msgs::msg::dds_::PoseStamped_ (idl/ros2), default partition, best
// effort and volatile (convoy_control_reader: it matches a ROS 2 publisher of the default
// reliable QoS and of the sensor-data QoS alike). Each sample is handed to `sink` on Fast DDS's
// thread with its receive times; malformed samples are dropped and counted.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "convoy/dds/participant.hpp"
#include "convoy/mocap/planar.hpp"
#include "convoy/scenario/mocap_file.hpp"

namespace convoy::mocap_app {

struct Received {
  mocap::Measurement measurement;
  std::int64_t wall_ns = 0;    // receive time, wall clock
  std::int64_t steady_ns = 0;  // receive time, monotonic
};

std::int64_t WallNowNs();
std::int64_t SteadyNowNs();

class Ros2Input {
 public:
  using Sink = std::function<void(Received&&)>;
  // Throws std::runtime_error with context.
  Ros2Input(dds::Participant& participant, const std::vector<scenario::MocapBodyConfig>& bodies,
            Sink sink);
  ~Ros2Input();
  Ros2Input(const Ros2Input&) = delete;
  Ros2Input& operator=(const Ros2Input&) = delete;

  std::uint64_t malformed() const { return malformed_.load(); }
  // Publishers matched, over every body's reader.
  int MatchedCount() const;

 private:
  class BodyReader;
  dds::Participant& participant_;
  Sink sink_;
  std::atomic<std::uint64_t> malformed_{0};
  std::vector<std::unique_ptr<BodyReader>> readers_;
};

}  // namespace convoy::mocap_app
