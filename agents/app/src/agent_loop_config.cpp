// AgentLoopConfig and the texts of the agent loop's enums (agent_loop.hpp).
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "convoy/agents/app/agent_loop.hpp"

namespace convoy::agents {
namespace {

template <typename T>
std::string Str(T value) {
  return std::to_string(value);
}

}  // namespace

void AgentLoopConfig::Validate() const {
  if (robot_id <= 0) {
    throw std::invalid_argument("agent loop: robot_id: expected > 0, got " + Str(robot_id));
  }
  if (!(step_s > 0.0) || !std::isfinite(step_s)) {
    throw std::invalid_argument("agent loop: step_s: expected a finite value > 0, got " +
                                Str(step_s));
  }
  if (stale_ns <= 0) {
    throw std::invalid_argument("agent loop: stale_ns: expected > 0, got " + Str(stale_ns));
  }
  if (leader_wait_ns < 0 || leader_wait_ns >= stale_ns) {
    throw std::invalid_argument("agent loop: leader_wait_ns: expected 0 <= wait < stale (" +
                                Str(stale_ns) + " ns), got " + Str(leader_wait_ns));
  }
  if (!(max_abs_position_m > 0.0) || !(max_abs_angle_rad > 0.0)) {
    throw std::invalid_argument("agent loop: max_abs_position_m, max_abs_angle_rad: expected > 0");
  }
  if (!(real_time_leader_wait_fraction >= 0.0 && real_time_leader_wait_fraction < 1.0)) {
    throw std::invalid_argument(
        "agent loop: real_time_leader_wait_fraction: expected [0, 1), got " +
        Str(real_time_leader_wait_fraction));
  }
  if (max_gap_ticks < 0) {
    throw std::invalid_argument("agent loop: max_gap_ticks: expected >= 0, got " +
                                Str(max_gap_ticks));
  }
  if (max_leader_extrapolation_ticks < 0) {
    throw std::invalid_argument("agent loop: max_leader_extrapolation_ticks: expected >= 0, got " +
                                Str(max_leader_extrapolation_ticks));
  }
  divergence.Validate(step_s);
}

std::int64_t AgentLoopConfig::EffectiveLeaderWaitNs() const {
  if (!real_time) return leader_wait_ns;
  // Rounded, not truncated: 0.35 * 0.01 s * 1e9 is 3499999.99... in binary.
  const std::int64_t fraction_ns = std::llround(real_time_leader_wait_fraction * step_s * 1e9);
  return std::min(leader_wait_ns, fraction_ns);
}

const char* ToString(PoseVerdict verdict) {
  switch (verdict) {
    case PoseVerdict::kAccepted:
      return "accepted";
    case PoseVerdict::kIgnored:
      return "ignored";
    case PoseVerdict::kNan:
      return "nan";
    case PoseVerdict::kInf:
      return "inf";
    case PoseVerdict::kOutOfRange:
      return "out_of_range";
    case PoseVerdict::kStale:
      return "stale";
  }
  return "unknown";
}

}  // namespace convoy::agents
