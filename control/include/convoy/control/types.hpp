#pragma once
// Shared small types of the control library (pure Eigen: no DDS, no Bullet, no clock, no I/O).
#include <Eigen/Core>
#include <numbers>

namespace convoy::control {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

inline constexpr double kPi = std::numbers::pi;

// What a step tells its caller about itself. A step never throws and never returns NaN
// torques: on anything but kOk the torques are zero and the observer state is unchanged.
enum class StepStatus {
  kOk = 0,
  kInvalidMeasurement,  // a pose or reference held NaN or inf, or the error overflowed
  kDegenerateGeometry,  // follower and leader closer than min_distance_m (A_F singular, Eq. 7)
  kStepMismatch,        // dt_s differs from the dt the observer was discretised for
};

const char* ToString(StepStatus status);

}  // namespace convoy::control
