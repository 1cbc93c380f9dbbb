// Reference trajectories: derivatives against central finite differences, waypoint
// interpolation (passes through the points, C1/C2 across knots, holds at the ends), validation;
// the follower's formation reference eta*(t).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "convoy/control/trajectory.hpp"
#include "test_support.hpp"

namespace convoy::control {
namespace {

using ::testing::HasSubstr;
using testing::kSeed;
using testing::Uniform;
using testing::UniformVec3;

Waypoints RandomWaypoints(std::mt19937& rng, int count) {
  Waypoints w;
  double t = Uniform(rng, -1.0, 1.0);
  for (int i = 0; i < count; ++i) {
    w.points.push_back({t, UniformVec3(rng, -2.0, 2.0)});
    t += Uniform(rng, 0.5, 3.0);
  }
  return w;
}

// qd and qdd against central differences of q at random times (away from waypoint knots,
// where q is only C2 and the second difference straddles a change of quintic).
void ExpectDerivativesMatchFiniteDifferences(const Trajectory& trajectory, double t_begin,
                                             double t_end, const std::vector<double>& knots,
                                             std::mt19937& rng) {
  const double h = 1e-4;
  int checked = 0;
  while (checked < 300) {
    const double t = Uniform(rng, t_begin, t_end);
    bool near_knot = false;
    for (double knot : knots) near_knot = near_knot || std::abs(t - knot) < 2 * h;
    if (near_knot) continue;
    const Reference before = Evaluate(trajectory, t - h);
    const Reference at = Evaluate(trajectory, t);
    const Reference after = Evaluate(trajectory, t + h);
    const Vec3 qd_fd = (after.q - before.q) / (2 * h);
    const Vec3 qdd_fd = (after.q - 2 * at.q + before.q) / (h * h);
    ASSERT_LT((at.qd - qd_fd).norm(), 1e-6 * (1 + at.qd.norm())) << "t=" << t;
    ASSERT_LT((at.qdd - qdd_fd).norm(), 1e-4 * (1 + at.qdd.norm())) << "t=" << t;
    ++checked;
  }
}

TEST(Trajectory, LissajousDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(kSeed + 30);
  ExpectDerivativesMatchFiniteDifferences(Lissajous{}, 0, 60, {}, rng);  // the paper's
  Lissajous l;
  l.center_x_m = 0.3;
  l.center_y_m = -0.2;
  l.amplitude_x_m = 0.7;
  l.amplitude_y_m = 1.3;
  l.omega_x_rad_s = 0.9;
  l.omega_y_rad_s = 1.7;
  l.phase_x_rad = 0.4;
  l.phase_y_rad = -1.1;
  l.theta_rad = 2.0;
  ExpectDerivativesMatchFiniteDifferences(l, -10, 10, {}, rng);
  // The paper's Lissajous: x* = cos(wt), y* = sin(2wt), theta* = 0 with w = 2 pi / 30.
  const Reference r = Evaluate(Lissajous{}, 7.5);
  EXPECT_NEAR(r.q[0], std::cos(kPi / 2), 1e-15);
  EXPECT_NEAR(r.q[1], std::sin(kPi), 1e-15);
  EXPECT_EQ(r.q[2], 0.0);
}

TEST(Trajectory, CircleDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(kSeed + 31);
  Circle c;
  c.center_x_m = 1.0;
  c.radius_m = 0.5;
  c.phase_rad = 0.3;
  c.theta_rad = -0.5;
  ExpectDerivativesMatchFiniteDifferences(c, 0, 60, {}, rng);
  for (double t : {0.0, 3.3, 17.0}) {
    const Reference r = Evaluate(c, t);
    EXPECT_NEAR((r.q.head<2>() - Vec3(1.0, 0.0, 0.0).head<2>()).norm(), 0.5, 1e-14);
    EXPECT_EQ(r.q[2], -0.5);
  }
}

TEST(Trajectory, LineDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(kSeed + 32);
  const Line line{Vec3(1, 2, 3), Vec3(0.1, -0.2, 0.3)};
  ExpectDerivativesMatchFiniteDifferences(line, -5, 5, {}, rng);
  EXPECT_LT((Evaluate(line, 2.0).q - Vec3(1.2, 1.6, 3.6)).norm(), 1e-15);
}

TEST(Trajectory, WaypointsDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(kSeed + 33);
  for (int trial = 0; trial < 10; ++trial) {
    const Waypoints w = RandomWaypoints(rng, 5);
    std::vector<double> knots;
    for (const auto& p : w.points) knots.push_back(p.t_s);
    ExpectDerivativesMatchFiniteDifferences(w, knots.front() - 1, knots.back() + 1, knots, rng);
  }
}

TEST(Trajectory, WaypointsPassThroughPointsAtTheirTimes) {
  std::mt19937 rng(kSeed + 34);
  const Waypoints w = RandomWaypoints(rng, 6);
  for (std::size_t i = 0; i < w.points.size(); ++i) {
    const Reference r = Evaluate(w, w.points[i].t_s);
    EXPECT_LT((r.q - w.points[i].q).norm(), 1e-12) << "waypoint " << i;
    EXPECT_LT(r.qdd.norm(), 1e-9) << "waypoint " << i;  // zero acceleration at waypoints
    // Interior knot velocity is the central difference of the neighbouring waypoints.
    if (i > 0 && i + 1 < w.points.size()) {
      const Vec3 expected =
          (w.points[i + 1].q - w.points[i - 1].q) / (w.points[i + 1].t_s - w.points[i - 1].t_s);
      EXPECT_LT((r.qd - expected).norm(), 1e-9) << "waypoint " << i;
    }
  }
}

TEST(Trajectory, WaypointsAreC1AndC2AcrossKnots) {
  std::mt19937 rng(kSeed + 35);
  for (int trial = 0; trial < 10; ++trial) {
    const Waypoints w = RandomWaypoints(rng, 5);
    for (const auto& knot : w.points) {  // including the two ends, where it starts/stops holding
      const double t = knot.t_s;
      // Left and right limits of the analytic derivatives agree.
      const double eps = 1e-9;
      const Reference left = Evaluate(w, t - eps), right = Evaluate(w, t + eps);
      ASSERT_LT((left.qd - right.qd).norm(), 1e-6) << "qd jumps at t=" << t;
      ASSERT_LT((left.qdd - right.qdd).norm(), 1e-6) << "qdd jumps at t=" << t;
      // Second-order one-sided finite differences of q from each side agree: no kink (C1) and
      // no jump in curvature (C2). A C1-only spline would jump by O(max |q''|), so tolerances
      // are relative to the curvature seen nearby.
      double curvature_scale = 1.0;
      for (int i = -20; i <= 20; ++i) {
        curvature_scale = std::max(curvature_scale, Evaluate(w, t + 0.025 * i).qdd.norm());
      }
      const double h = 1e-3;
      auto q = [&](int i) { return Evaluate(w, t + i * h).q; };
      const Vec3 slope_left = (3 * q(0) - 4 * q(-1) + q(-2)) / (2 * h);
      const Vec3 slope_right = (-3 * q(0) + 4 * q(1) - q(2)) / (2 * h);
      const Vec3 curvature_left = (2 * q(0) - 5 * q(-1) + 4 * q(-2) - q(-3)) / (h * h);
      const Vec3 curvature_right = (2 * q(0) - 5 * q(1) + 4 * q(2) - q(3)) / (h * h);
      ASSERT_LT((slope_left - slope_right).norm(), 1e-4 * curvature_scale) << "kink at t=" << t;
      ASSERT_LT((curvature_left - curvature_right).norm(), 1e-2 * curvature_scale)
          << "curvature jump at t=" << t;
    }
  }
}

TEST(Trajectory, WaypointsHoldAtTheEnds) {
  std::mt19937 rng(kSeed + 36);
  const Waypoints w = RandomWaypoints(rng, 4);
  for (double before : {w.points.front().t_s - 100.0, w.points.front().t_s - 1e-3}) {
    const Reference r = Evaluate(w, before);
    EXPECT_EQ(r.q, w.points.front().q);
    EXPECT_EQ(r.qd, Vec3::Zero());
    EXPECT_EQ(r.qdd, Vec3::Zero());
  }
  for (double after : {w.points.back().t_s + 1e-3, w.points.back().t_s + 100.0}) {
    const Reference r = Evaluate(w, after);
    EXPECT_EQ(r.q, w.points.back().q);
    EXPECT_EQ(r.qd, Vec3::Zero());
    EXPECT_EQ(r.qdd, Vec3::Zero());
  }
  // A single waypoint holds forever.
  Waypoints single;
  single.points.push_back({2.0, Vec3(1, 2, 3)});
  EXPECT_NO_THROW(Validate(single));
  for (double t : {0.0, 2.0, 5.0}) EXPECT_EQ(Evaluate(single, t).q, Vec3(1, 2, 3));
}

// Expects Validate(trajectory) to throw std::invalid_argument mentioning `fragment`.
void ExpectInvalid(const Trajectory& trajectory, const std::string& fragment) {
  try {
    Validate(trajectory);
    ADD_FAILURE() << "accepted; expected an error mentioning '" << fragment << "'";
  } catch (const std::invalid_argument& error) {
    EXPECT_THAT(error.what(), HasSubstr(fragment));
  }
}

TEST(Trajectory, ValidateRejectsMalformedTrajectories) {
  EXPECT_NO_THROW(Validate(Lissajous{}));
  EXPECT_NO_THROW(Validate(Circle{}));
  EXPECT_NO_THROW(Validate(Line{}));

  ExpectInvalid(Waypoints{}, "at least one point");
  Waypoints repeated;
  repeated.points = {{0.0, Vec3::Zero()}, {1.0, Vec3::Ones()}, {1.0, Vec3::Zero()}};
  ExpectInvalid(repeated, "t_s");
  Waypoints decreasing;
  decreasing.points = {{0.0, Vec3::Zero()}, {2.0, Vec3::Ones()}, {1.0, Vec3::Zero()}};
  ExpectInvalid(decreasing, "strictly increasing");
  Waypoints good;
  good.points = {{0.0, Vec3::Zero()}, {1.0, Vec3::Ones()}, {1.5, Vec3::Zero()}};
  EXPECT_NO_THROW(Validate(good));
  Waypoints nan_point = good;
  nan_point.points[1].q[2] = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid(nan_point, "waypoint 1");

  for (double radius : {0.0, -0.5}) {
    Circle c;
    c.radius_m = radius;
    ExpectInvalid(c, "radius_m");
  }
  Circle nan_circle;
  nan_circle.radius_m = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid(nan_circle, "circle");
  Lissajous bad_lissajous;
  bad_lissajous.omega_y_rad_s = std::numeric_limits<double>::infinity();
  ExpectInvalid(bad_lissajous, "lissajous");
  Line bad_line;
  bad_line.velocity[0] = std::numeric_limits<double>::quiet_NaN();
  ExpectInvalid(bad_line, "line");
}

TEST(FormationReference, EvaluateIsOffsetPlusSinusoid) {
  const FormationReference paper;  // (0.4, pi/4, 0), constant
  EXPECT_NO_THROW(paper.Validate());
  for (double t : {0.0, 1.0, 100.0}) EXPECT_EQ(Evaluate(paper, t), Vec3(0.4, kPi / 4, 0.0));

  FormationReference moving;
  moving.offset = Vec3(0.5, 0.2, -0.1);
  moving.amplitude = Vec3(0.1, 0.3, 0.0);
  moving.omega_rad_s = Vec3(1.0, 2.0, 3.0);
  moving.phase_rad = Vec3(0.5, 0.0, 1.0);
  EXPECT_NO_THROW(moving.Validate());
  const Vec3 eta = Evaluate(moving, 0.7);
  EXPECT_NEAR(eta[0], 0.5 + 0.1 * std::sin(0.7 + 0.5), 1e-15);
  EXPECT_NEAR(eta[1], 0.2 + 0.3 * std::sin(1.4), 1e-15);
  EXPECT_NEAR(eta[2], -0.1, 1e-15);
}

TEST(FormationReference, ValidateRejectsNonPositiveDistanceAndNonFinite) {
  FormationReference touching;
  touching.offset[0] = 0.3;
  touching.amplitude[0] = 0.3;  // d*(t) reaches 0: A_F singular (Eq. 7)
  try {
    touching.Validate();
    ADD_FAILURE() << "d* reaching 0 was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_THAT(error.what(), HasSubstr("d_m"));
  }
  FormationReference negative_amplitude;
  negative_amplitude.offset[0] = 0.3;
  negative_amplitude.amplitude[0] = -0.4;
  EXPECT_THROW(negative_amplitude.Validate(), std::invalid_argument);
  FormationReference negative;
  negative.offset[0] = -0.4;
  EXPECT_THROW(negative.Validate(), std::invalid_argument);
  FormationReference nan;
  nan.phase_rad[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(nan.Validate(), std::invalid_argument);
}

}  // namespace
}  // namespace convoy::control
