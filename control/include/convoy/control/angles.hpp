#pragma once
#include <cmath>

#include "convoy/control/types.hpp"

namespace convoy::control {

// Wraps an angle to (-pi, pi]. Angle errors (e_theta, e_alpha) are always wrapped.
inline double WrapAngle(double angle_rad) {
  if (angle_rad > -kPi && angle_rad <= kPi) return angle_rad;  // fast path: already wrapped
  double wrapped = std::remainder(angle_rad, 2.0 * kPi);       // in [-pi, pi]
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

}  // namespace convoy::control
