// PoseSensor: the motion capture of the paper's Section 5.2 (seeded noise, latency in ticks).
#include <cmath>
#include <limits>
#include <string>

#include "check.hpp"
#include "convoy/physics/plant.hpp"

namespace convoy::physics {
namespace {

constexpr double kMaxLatencyTicks = 1e6;

// SplitMix64: expands (seed, robot index) into independent xoshiro256** states.
std::uint64_t SplitMix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

// xoshiro256** (Blackman and Vigna): a fixed, portable stream for a seed, unlike
// std::normal_distribution whose algorithm the standard leaves to the library.
std::uint64_t Next(std::uint64_t (&s)[4]) {
  const std::uint64_t result = Rotl(s[1] * 5, 7) * 9;
  const std::uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = Rotl(s[3], 45);
  return result;
}

}  // namespace

void SensorConfig::Validate() const {
  constexpr const char* kConfig = "SensorConfig";
  internal::RequireNonNegativeField(kConfig, "position_noise_stddev_m", position_noise_stddev_m,
                                    "a standard deviation");
  internal::RequireNonNegativeField(kConfig, "angle_noise_stddev_rad", angle_noise_stddev_rad,
                                    "a standard deviation");
  internal::RequireNonNegativeField(kConfig, "latency_s", latency_s, "a latency");
}

PoseSensor::PoseSensor(SensorConfig config, std::size_t robots, double dt_s) : config_(config) {
  config_.Validate();
  if (robots == 0) internal::Reject("PoseSensor robots", "at least 1", robots);
  internal::RequirePositive("PoseSensor dt_s", dt_s);
  const double ticks = std::round(config_.latency_s / dt_s);
  if (!(ticks <= kMaxLatencyTicks)) {
    internal::Reject("SensorConfig.latency_s / dt_s", "at most 1e6 ticks", ticks);
  }
  latency_ticks_ = static_cast<std::size_t>(ticks);
  channels_.resize(robots);
  for (std::size_t i = 0; i < robots; ++i) {
    std::uint64_t x = config_.seed ^ (0xd1b54a32d192ed03ULL * (static_cast<std::uint64_t>(i) + 1));
    for (std::uint64_t& word : channels_[i].rng) word = SplitMix64(x);
  }
  ring_.assign(robots * (latency_ticks_ + 1), control::Vec3::Zero());
}

double PoseSensor::Gaussian(Channel& channel) {
  if (channel.has_spare) {
    channel.has_spare = false;
    return channel.spare;
  }
  // Box-Muller on two uniforms with 53 random bits; u1 in (0, 1] keeps the log finite.
  constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
  const double u1 = (static_cast<double>(Next(channel.rng) >> 11) + 1.0) * kScale;
  const double u2 = static_cast<double>(Next(channel.rng) >> 11) * kScale;
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * control::kPi * u2;
  channel.spare = radius * std::sin(angle);
  channel.has_spare = true;
  return radius * std::cos(angle);
}

control::Vec3 PoseSensor::Measure(std::size_t index, const RobotState& truth) {
  CONVOY_PLANT_CHECK(index < channels_.size(), "PoseSensor::Measure");
  Channel& channel = channels_[index];
  const std::size_t slots = latency_ticks_ + 1;
  control::Vec3* ring = ring_.data() + index * slots;
  ring[channel.head] = truth.q;
  if (channel.filled < slots) ++channel.filled;
  // Full ring: the slot after head was written latency_ticks_ calls ago. Otherwise slot 0 holds
  // the oldest pose recorded.
  const std::size_t read = channel.filled == slots ? (channel.head + 1) % slots : 0;
  channel.head = (channel.head + 1) % slots;
  control::Vec3 measured = ring[read];
  // Always draw three deviates so that the stream does not depend on which stddevs are zero.
  measured[0] += config_.position_noise_stddev_m * Gaussian(channel);
  measured[1] += config_.position_noise_stddev_m * Gaussian(channel);
  measured[2] += config_.angle_noise_stddev_rad * Gaussian(channel);
  return measured;
}

}  // namespace convoy::physics
