#include "convoy/agents/app/divergence_watchdog.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace convoy::agents {
namespace {

std::string Str(double value) { return std::to_string(value); }

std::size_t WindowSteps(const DivergenceConfig& config, double step_s) {
  return static_cast<std::size_t>(std::llround(config.saturation_window_s / step_s));
}

void RequireFiniteNonNegative(const char* field, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    throw std::invalid_argument(std::string("divergence: ") + field +
                                ": expected a finite value >= 0, got " + Str(value));
  }
}

}  // namespace

void DivergenceConfig::Validate(double step_s) const {
  if (!(std::isfinite(max_error_m) && max_error_m > 0.0)) {
    throw std::invalid_argument("divergence: max_error_m: expected a finite value > 0, got " +
                                Str(max_error_m));
  }
  if (!(std::isfinite(hard_error_m) && hard_error_m >= max_error_m)) {
    throw std::invalid_argument(
        "divergence: hard_error_m: expected a finite value >= max_error_m (" + Str(max_error_m) +
        "), got " + Str(hard_error_m));
  }
  RequireFiniteNonNegative("min_error_growth_m", min_error_growth_m);
  RequireFiniteNonNegative("max_error_duration_s", max_error_duration_s);
  RequireFiniteNonNegative("settled_error_m", settled_error_m);
  if (!(std::isfinite(settled_max_error_m) && settled_max_error_m > settled_error_m)) {
    throw std::invalid_argument(
        "divergence: settled_max_error_m: expected a finite value > settled_error_m (" +
        Str(settled_error_m) + "), got " + Str(settled_max_error_m));
  }
  RequireFiniteNonNegative("settled_duration_s", settled_duration_s);
  RequireFiniteNonNegative("settled_max_error_duration_s", settled_max_error_duration_s);
  if (!(std::isfinite(saturation_window_s) && saturation_window_s > 0.0) || !(step_s > 0.0) ||
      WindowSteps(*this, step_s) < 2 || WindowSteps(*this, step_s) > 1'000'000) {
    throw std::invalid_argument(
        "divergence: saturation_window_s: expected 2 to 1e6 control steps of " + Str(step_s) +
        " s, got " + Str(saturation_window_s) + " s");
  }
  if (!(max_saturated_fraction > 0.0 && max_saturated_fraction <= 1.0)) {
    throw std::invalid_argument("divergence: max_saturated_fraction: expected (0, 1], got " +
                                Str(max_saturated_fraction));
  }
  RequireFiniteNonNegative("saturation_arm_s", saturation_arm_s);
  if (!(std::isfinite(min_z_hat_growth) && min_z_hat_growth > 0.0)) {
    throw std::invalid_argument("divergence: min_z_hat_growth: expected a finite value > 0, got " +
                                Str(min_z_hat_growth));
  }
}

const char* ToString(DivergenceTrip::Cause cause) {
  switch (cause) {
    case DivergenceTrip::Cause::kNone:
      return "none";
    case DivergenceTrip::Cause::kError:
      return "error_bound";
    case DivergenceTrip::Cause::kSaturation:
      return "saturation";
  }
  return "unknown";
}

std::string Describe(const DivergenceTrip& trip) {
  if (trip.cause == DivergenceTrip::Cause::kNone) return "not diverged";
  char text[160];
  if (trip.cause == DivergenceTrip::Cause::kError) {
    std::snprintf(text, sizeof text, "error %.3f m past its bound %.3f m", trip.value, trip.bound);
  } else {
    std::snprintf(text, sizeof text,
                  "wheels saturated on %.0f %% of the window (bound %.0f %%) while |z_hat| grew "
                  "%.3g -> %.3g",
                  100.0 * trip.value, 100.0 * trip.bound, trip.z_hat_from, trip.z_hat_to);
  }
  return text;
}

DivergenceWatchdog::DivergenceWatchdog(const DivergenceConfig& config, double step_s)
    : config_(config),
      window_(WindowSteps(config, step_s)),
      arm_steps_(static_cast<std::size_t>(std::llround(config.saturation_arm_s / step_s))),
      error_steps_(static_cast<std::size_t>(std::llround(config.max_error_duration_s / step_s))),
      settled_steps_(static_cast<std::size_t>(std::llround(config.settled_duration_s / step_s))),
      settled_error_steps_(
          static_cast<std::size_t>(std::llround(config.settled_max_error_duration_s / step_s))) {}

void DivergenceWatchdog::Reset() {
  head_ = count_ = saturated_count_ = steps_since_reset_ = 0;
  steps_over_ = steps_below_settled_ = steps_over_settled_ = 0;
  settled_ = false;
  has_min_error_ = false;
  trip_ = DivergenceTrip{};
}

void DivergenceWatchdog::RestartSaturationTest() {
  head_ = count_ = saturated_count_ = steps_since_reset_ = 0;
}

double DivergenceWatchdog::saturated_fraction() const {
  return count_ == 0 ? 0.0 : static_cast<double>(saturated_count_) / static_cast<double>(count_);
}

bool DivergenceWatchdog::Update(domain::Role role, const control::Vec3& error,
                                const control::Vec3& z_hat, bool saturated) {
  if (!config_.enabled || tripped() || role == domain::Role::kOut) return false;
  const double error_m =
      role == domain::Role::kFollower ? std::abs(error[0]) : error.head<2>().norm();
  if (!std::isnan(error_m) && (!has_min_error_ || error_m < min_error_m_)) {
    min_error_m_ = error_m;
    has_min_error_ = true;
  }
  const bool grew = error_m > min_error_m_ + config_.min_error_growth_m;
  steps_over_ = error_m > config_.max_error_m && grew ? steps_over_ + 1 : 0;
  steps_below_settled_ = error_m < config_.settled_error_m ? steps_below_settled_ + 1 : 0;
  if (steps_below_settled_ > settled_steps_) settled_ = true;
  steps_over_settled_ =
      settled_ && error_m > config_.settled_max_error_m ? steps_over_settled_ + 1 : 0;
  const bool settled_trip = config_.settled_enabled && steps_over_settled_ > settled_error_steps_;
  if (std::isnan(error_m) || (grew && error_m > config_.hard_error_m) ||
      steps_over_ > error_steps_ || settled_trip) {
    const double bound = error_m > config_.hard_error_m ? config_.hard_error_m
                         : steps_over_ > error_steps_   ? config_.max_error_m
                                                        : config_.settled_max_error_m;
    trip_ = DivergenceTrip{DivergenceTrip::Cause::kError, error_m, bound};
    return true;
  }
  const Sample sample{saturated, z_hat.norm()};
  const std::size_t size = window_.size();
  if (count_ == size) {  // full: the oldest leaves, the new one takes its slot
    saturated_count_ -= window_[head_].saturated ? 1 : 0;
    window_[head_] = sample;
    head_ = (head_ + 1) % size;
  } else {
    window_[(head_ + count_) % size] = sample;
    ++count_;
  }
  saturated_count_ += saturated ? 1 : 0;
  ++steps_since_reset_;
  if (count_ < size || steps_since_reset_ < arm_steps_) return false;
  const double fraction = saturated_fraction();
  const double z_from = window_[head_].z_hat_norm;
  if (fraction > config_.max_saturated_fraction &&
      sample.z_hat_norm - z_from > config_.min_z_hat_growth) {
    trip_ = DivergenceTrip{DivergenceTrip::Cause::kSaturation, fraction,
                           config_.max_saturated_fraction, z_from, sample.z_hat_norm};
    return true;
  }
  return false;
}

}  // namespace convoy::agents
