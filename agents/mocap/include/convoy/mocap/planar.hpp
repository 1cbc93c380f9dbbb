#pragma once
// A motion-capture measurement (position and orientation of a rigid body in 3-D) as the planar
// pose (x, y, theta) of an omnidirectional robot on the floor, and the rigid transform from the
// motion-capture frame to the convoy's world frame. Pure.
//
// With R the rotation of the unit quaternion q = (x, y, z, w):
//   theta = atan2(R_10, R_00)  the heading of the body's x axis in the floor plane (the yaw of
//                              a Z-Y-X yaw-pitch-roll decomposition, exact for any roll/pitch);
//   tilt  = angle(R e_z, e_z)  = atan2(hypot(R_02, R_12), R_22): how far the body's z axis is
//                              from the vertical (acos(cos(pitch) cos(roll)) in Z-Y-X terms).
#include <cstdint>
#include <string>

namespace convoy::mocap {

struct Quaternion {
  double x = 0.0, y = 0.0, z = 0.0, w = 1.0;  // ROS 2's geometry_msgs/Quaternion order
};

// One rigid body's measurement, from either input.
struct Measurement {
  std::string body;           // the rigid body's name in the motion-capture system
  std::int64_t stamp_ns = 0;  // when it was measured, ns since the Unix epoch (wall clock)
  double x_m = 0.0, y_m = 0.0, z_m = 0.0;
  Quaternion q;
};

// A quaternion whose norm is further than this from 1 is refused (drivers send unit
// quaternions up to float rounding).
inline constexpr double kUnitQuaternionTolerance = 1e-3;

enum class PlanarStatus {
  kOk,
  kTilted,         // tilt above the limit: not standing on the floor
  kBadQuaternion,  // not finite, or not a unit quaternion
  kNotFinite,      // a position coordinate is nan or inf
};
const char* ToString(PlanarStatus status);

struct PlanarPose {
  PlanarStatus status = PlanarStatus::kOk;
  double x_m = 0.0, y_m = 0.0, theta_rad = 0.0;  // theta in (-pi, pi]
  double tilt_rad = 0.0;                         // in [0, pi]
};

// The planar pose of a body at (x_m, y_m) with orientation q; kTilted when its tilt exceeds
// max_tilt_rad (the pose is still filled in). q is normalised first.
PlanarPose ToPlanar(double x_m, double y_m, const Quaternion& q, double max_tilt_rad);

// The quaternion of yaw (about z), then pitch (about the new y), then roll (about the new x):
// R = Rz(yaw) Ry(pitch) Rx(roll). For tests and test publishers.
Quaternion FromYawPitchRoll(double yaw_rad, double pitch_rad, double roll_rad);

// p_world = R(yaw_rad) p_mocap + (x_m, y_m); theta_world = wrap(theta_mocap + yaw_rad).
struct FrameTransform {
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
  PlanarPose Apply(PlanarPose pose) const;
};

}  // namespace convoy::mocap
