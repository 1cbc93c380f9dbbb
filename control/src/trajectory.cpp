#include "convoy/control/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace convoy::control {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};

void RequireFinite(const char* what, double value) {
  if (!std::isfinite(value)) {
    std::ostringstream message;
    message << what << ": expected a finite number, got " << value;
    throw std::invalid_argument(message.str());
  }
}

Reference EvaluateLissajous(const Lissajous& l, double t) {
  const double ax = l.omega_x_rad_s * t + l.phase_x_rad;
  const double ay = l.omega_y_rad_s * t + l.phase_y_rad;
  Reference r;
  r.q = Vec3(l.center_x_m + l.amplitude_x_m * std::cos(ax),
             l.center_y_m + l.amplitude_y_m * std::sin(ay), l.theta_rad);
  r.qd = Vec3(-l.amplitude_x_m * l.omega_x_rad_s * std::sin(ax),
              l.amplitude_y_m * l.omega_y_rad_s * std::cos(ay), 0.0);
  r.qdd = Vec3(-l.amplitude_x_m * l.omega_x_rad_s * l.omega_x_rad_s * std::cos(ax),
               -l.amplitude_y_m * l.omega_y_rad_s * l.omega_y_rad_s * std::sin(ay), 0.0);
  return r;
}

Reference EvaluateCircle(const Circle& c, double t) {
  const double a = c.omega_rad_s * t + c.phase_rad;
  const double w = c.omega_rad_s;
  Reference r;
  r.q = Vec3(c.center_x_m + c.radius_m * std::cos(a), c.center_y_m + c.radius_m * std::sin(a),
             c.theta_rad);
  r.qd = Vec3(-c.radius_m * w * std::sin(a), c.radius_m * w * std::cos(a), 0.0);
  r.qdd = Vec3(-c.radius_m * w * w * std::cos(a), -c.radius_m * w * w * std::sin(a), 0.0);
  return r;
}

Reference EvaluateLine(const Line& l, double t) {
  Reference r;
  r.q = l.start + l.velocity * t;
  r.qd = l.velocity;
  return r;
}

Vec3 KnotVelocity(const std::vector<Waypoints::Point>& p, std::size_t i) {
  if (i == 0 || i + 1 == p.size()) return Vec3::Zero();
  return (p[i + 1].q - p[i - 1].q) / (p[i + 1].t_s - p[i - 1].t_s);
}

Reference EvaluateWaypoints(const Waypoints& w, double t) {
  const auto& p = w.points;
  Reference r;
  if (t <= p.front().t_s) {
    r.q = p.front().q;
    return r;
  }
  if (t >= p.back().t_s) {
    r.q = p.back().q;
    return r;
  }
  const auto next =
      std::upper_bound(p.begin(), p.end(), t,
                       [](double time, const Waypoints::Point& point) { return time < point.t_s; });
  const std::size_t i1 = static_cast<std::size_t>(next - p.begin());
  const std::size_t i0 = i1 - 1;
  const double h = p[i1].t_s - p[i0].t_s;
  const double s = (t - p[i0].t_s) / h;
  const double s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s;
  // Quintic Hermite basis with zero knot accelerations: position, velocity terms.
  const double h0 = 1 - 10 * s3 + 15 * s4 - 6 * s5, h5 = 1 - h0;
  const double h1 = s - 6 * s3 + 8 * s4 - 3 * s5, h4 = -4 * s3 + 7 * s4 - 3 * s5;
  const double dh5 = 30 * s2 - 60 * s3 + 30 * s4;
  const double dh1 = 1 - 18 * s2 + 32 * s3 - 15 * s4, dh4 = -12 * s2 + 28 * s3 - 15 * s4;
  const double ddh5 = 60 * s - 180 * s2 + 120 * s3;
  const double ddh1 = -36 * s + 96 * s2 - 60 * s3, ddh4 = -24 * s + 84 * s2 - 60 * s3;
  const Vec3 v0 = KnotVelocity(p, i0) * h, v1 = KnotVelocity(p, i1) * h;
  const Vec3 dp = p[i1].q - p[i0].q;
  r.q = p[i0].q + h5 * dp + h1 * v0 + h4 * v1;
  r.qd = (dh5 * dp + dh1 * v0 + dh4 * v1) / h;
  r.qdd = (ddh5 * dp + ddh1 * v0 + ddh4 * v1) / (h * h);
  return r;
}

}  // namespace

void Validate(const Trajectory& trajectory) {
  std::visit(
      Overloaded{
          [](const Lissajous& l) {
            for (double v :
                 {l.center_x_m, l.center_y_m, l.amplitude_x_m, l.amplitude_y_m, l.omega_x_rad_s,
                  l.omega_y_rad_s, l.phase_x_rad, l.phase_y_rad, l.theta_rad}) {
              RequireFinite("lissajous trajectory", v);
            }
          },
          [](const Circle& c) {
            for (double v : {c.center_x_m, c.center_y_m, c.radius_m, c.omega_rad_s, c.phase_rad,
                             c.theta_rad}) {
              RequireFinite("circle trajectory", v);
            }
            if (!(c.radius_m > 0.0)) {
              throw std::invalid_argument("circle trajectory radius_m: expected > 0, got " +
                                          std::to_string(c.radius_m));
            }
          },
          [](const Line& l) {
            if (!l.start.allFinite() || !l.velocity.allFinite()) {
              throw std::invalid_argument("line trajectory: expected finite start and velocity");
            }
          },
          [](const Waypoints& w) {
            if (w.points.empty()) {
              throw std::invalid_argument(
                  "waypoints trajectory: expected at least one point, got none");
            }
            for (std::size_t i = 0; i < w.points.size(); ++i) {
              RequireFinite("waypoint t_s", w.points[i].t_s);
              if (!w.points[i].q.allFinite()) {
                throw std::invalid_argument("waypoint " + std::to_string(i) +
                                            ": expected finite coordinates");
              }
              if (i > 0 && !(w.points[i].t_s > w.points[i - 1].t_s)) {
                std::ostringstream message;
                message << "waypoint " << i << " t_s: expected > " << w.points[i - 1].t_s
                        << " (strictly increasing times), got " << w.points[i].t_s;
                throw std::invalid_argument(message.str());
              }
            }
          },
      },
      trajectory);
}

Reference Evaluate(const Trajectory& trajectory, double t_s) {
  return std::visit(Overloaded{
                        [t_s](const Lissajous& l) { return EvaluateLissajous(l, t_s); },
                        [t_s](const Circle& c) { return EvaluateCircle(c, t_s); },
                        [t_s](const Line& l) { return EvaluateLine(l, t_s); },
                        [t_s](const Waypoints& w) { return EvaluateWaypoints(w, t_s); },
                    },
                    trajectory);
}

void FormationReference::Validate() const {
  if (!offset.allFinite() || !amplitude.allFinite() || !omega_rad_s.allFinite() ||
      !phase_rad.allFinite()) {
    throw std::invalid_argument("formation reference: expected finite values");
  }
  // d*(t) must stay strictly positive: A_F is singular at d = 0 (Eq. 7).
  if (!(offset[0] - std::abs(amplitude[0]) > 0.0)) {
    std::ostringstream message;
    message << "formation reference d_m: expected offset - |amplitude| > 0 m, got "
            << offset[0] - std::abs(amplitude[0]);
    throw std::invalid_argument(message.str());
  }
}

Vec3 Evaluate(const FormationReference& reference, double t_s) {
  Vec3 eta;
  for (int i = 0; i < 3; ++i) {
    eta[i] =
        reference.offset[i] +
        reference.amplitude[i] * std::sin(reference.omega_rad_s[i] * t_s + reference.phase_rad[i]);
  }
  return eta;
}

}  // namespace convoy::control
