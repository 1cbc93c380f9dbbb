#include "convoy/mocap/planar.hpp"

#include <cmath>

#include "convoy/control/angles.hpp"

namespace convoy::mocap {

const char* ToString(PlanarStatus status) {
  switch (status) {
    case PlanarStatus::kOk:
      return "ok";
    case PlanarStatus::kTilted:
      return "tilted";
    case PlanarStatus::kBadQuaternion:
      return "bad_quaternion";
    case PlanarStatus::kNotFinite:
      return "not_finite";
  }
  return "unknown";
}

PlanarPose ToPlanar(double x_m, double y_m, const Quaternion& q, double max_tilt_rad) {
  PlanarPose pose;
  if (!std::isfinite(x_m) || !std::isfinite(y_m)) {
    pose.status = PlanarStatus::kNotFinite;
    return pose;
  }
  pose.x_m = x_m;
  pose.y_m = y_m;
  const double norm = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  if (!std::isfinite(norm) || std::abs(norm - 1.0) > kUnitQuaternionTolerance) {
    pose.status = PlanarStatus::kBadQuaternion;
    return pose;
  }
  const double x = q.x / norm, y = q.y / norm, z = q.z / norm, w = q.w / norm;
  // Columns 0 and 2 of R (the body's x and z axes in the world).
  const double r00 = 1.0 - 2.0 * (y * y + z * z);
  const double r10 = 2.0 * (x * y + w * z);
  const double r02 = 2.0 * (x * z + w * y);
  const double r12 = 2.0 * (y * z - w * x);
  const double r22 = 1.0 - 2.0 * (x * x + y * y);
  pose.theta_rad = control::WrapAngle(std::atan2(r10, r00));
  pose.tilt_rad = std::atan2(std::hypot(r02, r12), r22);
  if (pose.tilt_rad > max_tilt_rad) pose.status = PlanarStatus::kTilted;
  return pose;
}

Quaternion FromYawPitchRoll(double yaw_rad, double pitch_rad, double roll_rad) {
  const double cy = std::cos(yaw_rad / 2), sy = std::sin(yaw_rad / 2);
  const double cp = std::cos(pitch_rad / 2), sp = std::sin(pitch_rad / 2);
  const double cr = std::cos(roll_rad / 2), sr = std::sin(roll_rad / 2);
  Quaternion q;
  q.w = cy * cp * cr + sy * sp * sr;
  q.x = cy * cp * sr - sy * sp * cr;
  q.y = cy * sp * cr + sy * cp * sr;
  q.z = sy * cp * cr - cy * sp * sr;
  return q;
}

PlanarPose FrameTransform::Apply(PlanarPose pose) const {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const double x = pose.x_m, y = pose.y_m;
  pose.x_m = c * x - s * y + x_m;
  pose.y_m = s * x + c * y + y_m;
  pose.theta_rad = control::WrapAngle(pose.theta_rad + yaw_rad);
  return pose;
}

}  // namespace convoy::mocap
