#pragma once
// Reference trajectories q*(t) for a leader, with first and second derivatives.
#include <variant>
#include <vector>

#include "convoy/control/types.hpp"

namespace convoy::control {

struct Reference {
  Vec3 q = Vec3::Zero();    // (x_m, y_m, theta_rad)
  Vec3 qd = Vec3::Zero();   // first derivative
  Vec3 qdd = Vec3::Zero();  // second derivative
};

// x = cx + ax cos(wx t + phx), y = cy + ay sin(wy t + phy), theta = theta0.
// The paper's Section 5.1: ax = ay = 1, wx = w, wy = 2w, w = 2 pi / 30.
struct Lissajous {
  double center_x_m = 0.0, center_y_m = 0.0;
  double amplitude_x_m = 1.0, amplitude_y_m = 1.0;
  double omega_x_rad_s = 2.0 * kPi / 30.0, omega_y_rad_s = 4.0 * kPi / 30.0;
  double phase_x_rad = 0.0, phase_y_rad = 0.0;
  double theta_rad = 0.0;
};

// x = cx + R cos(w t + ph), y = cy + R sin(w t + ph), theta = theta0.
struct Circle {
  double center_x_m = 0.0, center_y_m = 0.0;
  double radius_m = 0.5;
  double omega_rad_s = 2.0 * kPi / 30.0;
  double phase_rad = 0.0;
  double theta_rad = 0.0;
};

// q = start + velocity t.
struct Line {
  Vec3 start = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();  // (m/s, m/s, rad/s)
};

// Smooth (C2) path through timed waypoints: quintic Hermite segments, velocities at interior
// waypoints by central differences, zero velocity at the ends, zero acceleration at waypoints.
// Before the first time it holds the first waypoint, after the last time the last one.
struct Waypoints {
  struct Point {
    double t_s = 0.0;
    Vec3 q = Vec3::Zero();
  };
  std::vector<Point> points;  // strictly increasing t_s, at least one point
};

using Trajectory = std::variant<Lissajous, Circle, Line, Waypoints>;

// Throws std::invalid_argument on a malformed trajectory (e.g. non-increasing waypoint times).
void Validate(const Trajectory& trajectory);
Reference Evaluate(const Trajectory& trajectory, double t_s);

// Follower reference eta*(t) = offset + amplitude .* sin(omega t + phase) per component
// (d_m, alpha_rad, theta_rad); constant when amplitude is zero (the paper: (0.4, pi/4, 0)).
struct FormationReference {
  Vec3 offset = Vec3(0.4, kPi / 4.0, 0.0);
  Vec3 amplitude = Vec3::Zero();
  Vec3 omega_rad_s = Vec3::Zero();
  Vec3 phase_rad = Vec3::Zero();
  void Validate() const;
};
Vec3 Evaluate(const FormationReference& reference, double t_s);

}  // namespace convoy::control
