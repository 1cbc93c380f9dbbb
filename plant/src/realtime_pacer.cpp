#include "convoy/plant_app/realtime_pacer.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace convoy::plant_app {

namespace {

std::string Ms(RealtimePacer::Clock::duration d) {
  return std::to_string(std::chrono::duration<double, std::milli>(d).count()) + " ms";
}

}  // namespace

void RealtimePacer::Config::Validate() const {
  if (period <= Clock::duration::zero()) {
    throw std::invalid_argument("realtime: expected a period > 0, got " + Ms(period));
  }
  if (stall_threshold <= Clock::duration::zero()) {
    throw std::invalid_argument("realtime: expected a stall threshold > 0, got " +
                                Ms(stall_threshold));
  }
}

RealtimePacer::Config RealtimePacer::ForPeriod(Clock::duration period) {
  return {period, std::max<Clock::duration>(kStallPeriods * period, kMinStallThreshold)};
}

RealtimePacer::RealtimePacer(Config config) : config_(config) { config_.Validate(); }

void RealtimePacer::Start(std::uint64_t first_tick, Clock::time_point origin) {
  first_tick_ = first_tick;
  origin_ = origin;
}

RealtimePacer::Clock::time_point RealtimePacer::Due(std::uint64_t tick) const {
  return origin_ + static_cast<Clock::rep>(tick - first_tick_) * config_.period;
}

RealtimePacer::Clock::duration RealtimePacer::Begin(std::uint64_t tick, Clock::time_point now) {
  const Clock::duration late = now - Due(tick);
  if (late <= config_.stall_threshold) return Clock::duration::zero();
  ++stalls_;
  stalled_ += late;
  Start(tick, now);
  return late;
}

}  // namespace convoy::plant_app
