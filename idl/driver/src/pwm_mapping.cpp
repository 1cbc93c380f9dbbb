#include "convoy/driver/pwm_mapping.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace convoy::driver {

namespace {

[[noreturn]] void Refuse(const char* field, const char* expected, double got) {
  std::ostringstream what;
  what << field << ": expected " << expected << ", got " << got;
  throw std::invalid_argument(what.str());
}

}  // namespace

void PwmMapping::Validate() const {
  if (!(std::isfinite(gain_pwm_per_nm) && gain_pwm_per_nm > 0.0)) {
    Refuse("gain_pwm_per_nm", "a finite number > 0", gain_pwm_per_nm);
  }
  if (!(std::isfinite(dead_zone_pwm) && dead_zone_pwm >= 0.0)) {
    Refuse("dead_zone_pwm", "a finite number >= 0", dead_zone_pwm);
  }
  if (max_pwm <= 0 || max_pwm > 32767) Refuse("max_pwm", "1..32767", max_pwm);
  if (dead_zone_pwm >= max_pwm) Refuse("dead_zone_pwm", "below max_pwm", dead_zone_pwm);
}

int TorqueToPwm(const PwmMapping& mapping, double tau_nm) {
  if (!std::isfinite(tau_nm) || tau_nm == 0.0) return 0;
  const double sign = tau_nm > 0.0 ? 1.0 : -1.0;
  const double pwm = mapping.gain_pwm_per_nm * tau_nm + mapping.dead_zone_pwm * sign;  // Eq. 22
  const double limit = static_cast<double>(mapping.max_pwm);
  return static_cast<int>(std::lround(std::clamp(pwm, -limit, limit)));
}

double PwmToTorque(const PwmMapping& mapping, int pwm) {
  const int clamped = std::clamp(pwm, -mapping.max_pwm, mapping.max_pwm);
  const double magnitude = std::abs(static_cast<double>(clamped));
  if (magnitude <= mapping.dead_zone_pwm) return 0.0;
  const double tau_nm = (magnitude - mapping.dead_zone_pwm) / mapping.gain_pwm_per_nm;
  return clamped > 0 ? tau_nm : -tau_nm;
}

double MaxTorqueNm(const PwmMapping& mapping) {
  return (static_cast<double>(mapping.max_pwm) - mapping.dead_zone_pwm) / mapping.gain_pwm_per_nm;
}

}  // namespace convoy::driver
