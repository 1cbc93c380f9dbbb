#pragma once
// What convoy-mocap makes of its measurements, without DDS, sockets or a clock: each known
// body's measurement becomes one convoy pose of its robot, with the validity rule
//
//   valid = the position is finite, the quaternion is a unit one, the tilt is <= max_tilt_rad
//           and the latency (receive wall time - stamp) is within [-max_latency_ms,
//           max_latency_ms] (a stamp ahead of the receive time by more: clocks not synchronised);
//
// and a body that was seen and has had no measurement for lost_after_ms is lost: one invalid
// pose (its last position, its last stamp) goes out then and again every lost_after_ms while it
// stays lost. Measurements of unknown bodies, and of a body's stamp not newer than the last one
// it published (a duplicate or a reordered datagram), publish nothing; everything is counted.
// Each robot's poses carry its own frame counter as tick (1, 2, ...).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "convoy/mocap/planar.hpp"

namespace convoy::mocap {

struct CoreConfig {
  std::vector<std::pair<std::string, int>> bodies;  // body name -> robot id (> 0), unique both
  double max_tilt_rad = 0.35;
  double lost_after_ms = 100.0;
  double max_latency_ms = 100.0;
  FrameTransform frame;

  // Throws std::invalid_argument ("bodies: expected unique names, got \"r1\" twice").
  void Validate() const;
};

enum class Verdict {
  kValid,
  kTilted,
  kBadQuaternion,
  kNotFinite,
  kLate,   // latency above max_latency_ms
  kAhead,  // stamp ahead of the receive time by more than max_latency_ms
  kLost,   // no measurement for lost_after_ms
};
const char* ToString(Verdict verdict);

// One convoy pose to publish (the fields of msg::Pose that a bridge knows).
struct PoseOut {
  int robot_id = 0;
  std::uint64_t tick = 0;     // the robot's frame counter
  std::int64_t stamp_ns = 0;  // the measurement's stamp
  double x_m = 0.0, y_m = 0.0, theta_rad = 0.0;
  bool valid = false;
  Verdict verdict = Verdict::kValid;
  double latency_ms = 0.0;  // receive wall time - stamp
};

struct CoreCounts {
  std::uint64_t measurements = 0;  // every measurement handed in
  std::uint64_t valid = 0, tilted = 0, bad_quaternion = 0, not_finite = 0, late = 0, ahead = 0;
  std::uint64_t unknown_body = 0;  // ignored: no body of that name
  std::uint64_t not_newer = 0;     // ignored: stamp <= the body's last
  std::uint64_t lost = 0;          // invalid poses for lost bodies
};

// Latencies of the valid and invalid measurements published since the last Take.
struct LatencyStats {
  std::uint64_t count = 0;
  double sum_ms = 0.0, min_ms = 0.0, max_ms = 0.0;
  void Add(double latency_ms);
  double MeanMs() const { return count == 0 ? 0.0 : sum_ms / static_cast<double>(count); }
};

class MocapCore {
 public:
  explicit MocapCore(CoreConfig config);  // validates

  // A measurement received at receive_wall_ns (the wall clock the stamps use) and
  // receive_steady_ns (a monotonic clock, for loss). The pose to publish, or none.
  std::optional<PoseOut> OnMeasurement(const Measurement& m, std::int64_t receive_wall_ns,
                                       std::int64_t receive_steady_ns);
  // Appends an invalid pose for each body lost at now_steady_ns (see the top of this file).
  void CheckLost(std::int64_t now_steady_ns, std::vector<PoseOut>& out);

  const CoreCounts& counts() const { return counts_; }
  LatencyStats TakeLatency();
  const CoreConfig& config() const { return config_; }

 private:
  struct Body {
    int robot_id = 0;
    bool seen = false;
    std::uint64_t tick = 0;
    std::int64_t last_stamp_ns = 0;
    std::int64_t last_receive_steady_ns = 0;
    std::int64_t next_lost_steady_ns = 0;  // when the next lost pose is due
    double x_m = 0.0, y_m = 0.0, theta_rad = 0.0;
  };

  CoreConfig config_;
  std::unordered_map<std::string, std::size_t> index_;  // body name -> bodies_
  std::vector<Body> bodies_;
  CoreCounts counts_;
  LatencyStats latency_;
};

}  // namespace convoy::mocap
