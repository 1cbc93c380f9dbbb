#include "convoy/mocap/mocap_core.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

namespace convoy::mocap {

namespace {

std::int64_t MsToNs(double ms) { return static_cast<std::int64_t>(std::llround(ms * 1e6)); }

Verdict VerdictOf(PlanarStatus status) {
  switch (status) {
    case PlanarStatus::kOk:
      return Verdict::kValid;
    case PlanarStatus::kTilted:
      return Verdict::kTilted;
    case PlanarStatus::kBadQuaternion:
      return Verdict::kBadQuaternion;
    case PlanarStatus::kNotFinite:
      return Verdict::kNotFinite;
  }
  return Verdict::kBadQuaternion;
}

}  // namespace

const char* ToString(Verdict verdict) {
  switch (verdict) {
    case Verdict::kValid:
      return "valid";
    case Verdict::kTilted:
      return "tilted";
    case Verdict::kBadQuaternion:
      return "bad_quaternion";
    case Verdict::kNotFinite:
      return "not_finite";
    case Verdict::kLate:
      return "late";
    case Verdict::kAhead:
      return "ahead";
    case Verdict::kLost:
      return "lost";
  }
  return "unknown";
}

void CoreConfig::Validate() const {
  if (bodies.empty()) throw std::invalid_argument("bodies: expected at least one, got none");
  std::set<std::string> names;
  std::set<int> robots;
  for (const auto& [name, robot_id] : bodies) {
    if (name.empty()) throw std::invalid_argument("bodies: expected a name, got \"\"");
    if (!names.insert(name).second) {
      throw std::invalid_argument("bodies: expected unique names, got \"" + name + "\" twice");
    }
    if (robot_id <= 0) {
      throw std::invalid_argument("bodies: expected robot ids > 0, got " +
                                  std::to_string(robot_id));
    }
    if (!robots.insert(robot_id).second) {
      throw std::invalid_argument("bodies: expected one body per robot, got robot " +
                                  std::to_string(robot_id) + " twice");
    }
  }
  const auto positive = [](const char* what, double value) {
    if (!(std::isfinite(value) && value > 0.0)) {
      throw std::invalid_argument(std::string(what) + ": expected > 0, got " +
                                  std::to_string(value));
    }
  };
  positive("max_tilt_rad", max_tilt_rad);
  positive("lost_after_ms", lost_after_ms);
  positive("max_latency_ms", max_latency_ms);
  if (!std::isfinite(frame.x_m) || !std::isfinite(frame.y_m) || !std::isfinite(frame.yaw_rad)) {
    throw std::invalid_argument("frame: expected finite numbers");
  }
}

void LatencyStats::Add(double latency_ms) {
  min_ms = count == 0 ? latency_ms : std::min(min_ms, latency_ms);
  max_ms = count == 0 ? latency_ms : std::max(max_ms, latency_ms);
  sum_ms += latency_ms;
  ++count;
}

MocapCore::MocapCore(CoreConfig config) : config_(std::move(config)) {
  config_.Validate();
  bodies_.reserve(config_.bodies.size());
  for (const auto& [name, robot_id] : config_.bodies) {
    index_.emplace(name, bodies_.size());
    Body body;
    body.robot_id = robot_id;
    bodies_.push_back(body);
  }
}

std::optional<PoseOut> MocapCore::OnMeasurement(const Measurement& m, std::int64_t receive_wall_ns,
                                                std::int64_t receive_steady_ns) {
  ++counts_.measurements;
  const auto it = index_.find(m.body);
  if (it == index_.end()) {
    ++counts_.unknown_body;
    return std::nullopt;
  }
  Body& body = bodies_[it->second];
  if (body.seen && m.stamp_ns <= body.last_stamp_ns) {
    ++counts_.not_newer;
    return std::nullopt;
  }
  const PlanarPose planar = config_.frame.Apply(ToPlanar(m.x_m, m.y_m, m.q, config_.max_tilt_rad));
  PoseOut pose;
  pose.robot_id = body.robot_id;
  pose.tick = ++body.tick;
  pose.stamp_ns = m.stamp_ns;
  pose.x_m = planar.x_m;
  pose.y_m = planar.y_m;
  pose.theta_rad = planar.theta_rad;
  pose.latency_ms = static_cast<double>(receive_wall_ns - m.stamp_ns) * 1e-6;
  pose.verdict = VerdictOf(planar.status);
  if (pose.verdict == Verdict::kValid) {
    if (pose.latency_ms > config_.max_latency_ms) pose.verdict = Verdict::kLate;
    if (pose.latency_ms < -config_.max_latency_ms) pose.verdict = Verdict::kAhead;
  }
  pose.valid = pose.verdict == Verdict::kValid;
  switch (pose.verdict) {
    case Verdict::kValid:
      ++counts_.valid;
      break;
    case Verdict::kTilted:
      ++counts_.tilted;
      break;
    case Verdict::kBadQuaternion:
      ++counts_.bad_quaternion;
      break;
    case Verdict::kNotFinite:
      ++counts_.not_finite;
      break;
    case Verdict::kLate:
      ++counts_.late;
      break;
    case Verdict::kAhead:
      ++counts_.ahead;
      break;
    case Verdict::kLost:
      break;
  }
  latency_.Add(pose.latency_ms);
  body.seen = true;
  body.last_stamp_ns = m.stamp_ns;
  body.last_receive_steady_ns = receive_steady_ns;
  body.next_lost_steady_ns = receive_steady_ns + MsToNs(config_.lost_after_ms);
  body.x_m = pose.x_m;
  body.y_m = pose.y_m;
  body.theta_rad = pose.theta_rad;
  return pose;
}

void MocapCore::CheckLost(std::int64_t now_steady_ns, std::vector<PoseOut>& out) {
  const std::int64_t period_ns = MsToNs(config_.lost_after_ms);
  for (Body& body : bodies_) {
    if (!body.seen || now_steady_ns < body.next_lost_steady_ns) continue;
    PoseOut pose;
    pose.robot_id = body.robot_id;
    pose.tick = ++body.tick;
    pose.stamp_ns = body.last_stamp_ns;
    pose.x_m = body.x_m;
    pose.y_m = body.y_m;
    pose.theta_rad = body.theta_rad;
    pose.valid = false;
    pose.verdict = Verdict::kLost;
    out.push_back(pose);
    ++counts_.lost;
    body.next_lost_steady_ns = now_steady_ns + period_ns;
  }
}

LatencyStats MocapCore::TakeLatency() {
  const LatencyStats taken = latency_;
  latency_ = LatencyStats{};
  return taken;
}

}  // namespace convoy::mocap
