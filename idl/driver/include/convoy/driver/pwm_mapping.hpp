#pragma once
// Wheel torque <-> motor PWM, the paper's Eq. 22: PWM_i = 72.7802 tau_i + 10.917 sign(tau_i),
// whose second term compensates the gearbox dead zone. Per robot the coefficients and the
// board's PWM range come from its robot config. Pure: no I/O, no clock.
#include <string>

namespace convoy::driver {

struct PwmMapping {
  double gain_pwm_per_nm = 72.7802;  // Eq. 22's slope
  double dead_zone_pwm = 10.917;     // Eq. 22's offset: the PWM below which the wheel stays put
  int max_pwm = 255;                 // the board's range is -max_pwm..max_pwm

  // Throws std::invalid_argument naming the field ("gain_pwm_per_nm: expected > 0, got -1").
  void Validate() const;
};

// The PWM a board gets for `tau_nm` (Eq. 22), rounded to the nearest integer and clamped to
// +-max_pwm; 0 for a torque of 0 and for a torque that is not finite (a driver never commands
// motion it cannot account for).
int TorqueToPwm(const PwmMapping& mapping, double tau_nm);

// What a wheel driven with `pwm` delivers, as the simulated board models it (the inverse of
// Eq. 22): 0 inside the dead zone (|pwm| <= dead_zone_pwm), else
// (pwm - dead_zone_pwm sign(pwm)) / gain_pwm_per_nm; `pwm` is clamped to +-max_pwm first.
double PwmToTorque(const PwmMapping& mapping, int pwm);

// The largest torque TorqueToPwm can express without clamping.
double MaxTorqueNm(const PwmMapping& mapping);

}  // namespace convoy::driver
