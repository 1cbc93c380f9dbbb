#include "convoy/plant_app/lockstep_scheduler.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace convoy::plant_app {

namespace {

std::string Ms(LockstepScheduler::Clock::duration d) {
  return std::to_string(std::chrono::duration<double, std::milli>(d).count()) + " ms";
}

}  // namespace

void LockstepScheduler::Config::Validate() const {
  if (robots == 0) throw std::invalid_argument("lockstep: expected at least 1 robot, got 0");
  if (deadline <= Clock::duration::zero()) {
    throw std::invalid_argument("lockstep: expected a deadline > 0, got " + Ms(deadline));
  }
  if (retry <= Clock::duration::zero()) {
    throw std::invalid_argument("lockstep: expected a retry period > 0, got " + Ms(retry));
  }
  if (warmup_ticks > 0 && warmup_deadline <= Clock::duration::zero()) {
    throw std::invalid_argument("lockstep: expected a warm-up deadline > 0, got " +
                                Ms(warmup_deadline));
  }
  if (startup_timeout <= Clock::duration::zero()) {
    throw std::invalid_argument("lockstep: expected a startup timeout > 0, got " +
                                Ms(startup_timeout));
  }
}

LockstepScheduler::LockstepScheduler(Config config)
    : config_(config), out_(config.robots, 0), answered_(config.robots, 0), misses_(config.robots) {
  config_.Validate();
}

void LockstepScheduler::SetOut(std::size_t index, bool out) { out_[index] = out ? 1 : 0; }

void LockstepScheduler::BeginTick(std::uint64_t tick, Clock::time_point now) {
  tick_ = tick;
  std::fill(answered_.begin(), answered_.end(), 0);
  misses_.BeginTick();
  const Clock::duration deadline = tick == 0 ? config_.startup_timeout
                                   : tick <= config_.warmup_ticks
                                       ? std::max(config_.deadline, config_.warmup_deadline)
                                       : config_.deadline;
  deadline_at_ = now + deadline;
  next_retry_at_ = now + config_.retry;
}

bool LockstepScheduler::OnAnswer(std::size_t index, std::uint64_t tick) {
  if (index >= answered_.size() || tick != tick_ || answered_[index] != 0) return false;
  answered_[index] = 1;
  return true;
}

bool LockstepScheduler::Complete() const {
  for (std::size_t i = 0; i < out_.size(); ++i) {
    if (missing(i)) return false;
  }
  return true;
}

LockstepScheduler::Action LockstepScheduler::Poll(Clock::time_point now) {
  if (Complete()) return Action::kStep;
  if (now >= deadline_at_) return tick_ == 0 ? Action::kStartupTimeout : Action::kDeadline;
  if (now >= next_retry_at_) {
    // Skip the retries that are already overdue (a late poll retries once, not in a burst).
    while (next_retry_at_ <= now) next_retry_at_ += config_.retry;
    ++retries_;
    return Action::kRetry;
  }
  return Action::kWait;
}

LockstepScheduler::Clock::time_point LockstepScheduler::NextWakeup() const {
  return std::min(deadline_at_, next_retry_at_);
}

std::size_t LockstepScheduler::EndTick() {
  std::size_t misses = 0;
  for (std::size_t i = 0; i < out_.size(); ++i) {
    misses_.Count(i, missing(i));
    if (missing(i)) ++misses;
  }
  return misses;
}

std::vector<std::size_t> LockstepScheduler::Missing() const {
  std::vector<std::size_t> result;
  for (std::size_t i = 0; i < out_.size(); ++i) {
    if (missing(i)) result.push_back(i);
  }
  return result;
}

}  // namespace convoy::plant_app
