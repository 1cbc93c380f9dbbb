// BulletPlant: follows the model plant on flat frictionless ground (the acceptance criterion),
// is deterministic, and adds what the model lacks: slopes, friction, contacts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "convoy/physics/plant.hpp"
#include "test_support.hpp"

namespace convoy::physics {
namespace {

using testing::At;
using testing::OmniParams;
using testing::TorquesFor;
using testing::Validated;
using testing::Vec3;

constexpr double kDt = 0.01;

// Varying sinusoidal torques, different per robot: the wheel torques that give a sinusoidal
// body-frame force of about 1.5 N and torque of 0.016 N m (each wheel well inside the 1.4 N m
// limit). As the robots turn, the world-frame force builds speeds up to about 3.7 m/s: harder
// than the paper's experiments (0.8 m/s). Open loop: the same sequence for both plants.
Vec3 SinusoidalTorque(std::size_t robot, double t) {
  const double k = static_cast<double>(robot);
  const Vec3 body_force(1.5 * std::sin(1.1 * t + k), 1.4 * std::cos(0.9 * t + 2.0 * k),
                        0.016 * std::sin(1.3 * t + 0.5 * k));
  return TorquesFor(OmniParams{}, 0.0, body_force);
}

TEST(BulletPlant, FollowsModelPlantWithinOneMillimetre) {
  // Acceptance criterion: flat frictionless ground, same torques, 10 s at dt = 0.01 s.
  std::vector<OmniParams> robots(4);
  robots[3].mass_kg = 2.5;  // a different robot too
  robots[3].body_inertia_kgm2 = 0.01;
  std::vector<RobotState> initial = {At(0, 0, 0.2), At(20, 0, -1.0), At(0, 20, 3.0),
                                     At(20, 20, 0.0)};
  initial[1].q_dot = Vec3(0.2, -0.1, 0.5);
  initial[3].q_dot = Vec3(-0.3, 0.0, -1.0);
  ModelPlant model(robots, initial, 10);
  BulletPlant bullet(robots, initial, BulletConfig{});
  std::vector<Vec3> tau(robots.size()), psi(robots.size(), Vec3::Zero());
  psi[2] = Vec3(0.05, -0.05, 0.2);  // the disturbance input too
  double max_position_m = 0.0, max_angle_rad = 0.0, max_travel_m = 0.0, max_speed_mps = 0.0,
         max_turn_rad = 0.0;
  for (int k = 0; k < 1000; ++k) {
    for (std::size_t i = 0; i < robots.size(); ++i) tau[i] = SinusoidalTorque(i, k * kDt);
    model.Step(tau, psi, kDt);
    bullet.Step(tau, psi, kDt);
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const RobotState& a = model.state(i);
      const RobotState& b = bullet.state(i);
      max_position_m = std::max(max_position_m, (a.q.head<2>() - b.q.head<2>()).norm());
      max_angle_rad = std::max(max_angle_rad, std::abs(a.q[2] - b.q[2]));
      max_travel_m = std::max(max_travel_m, (a.q.head<2>() - initial[i].q.head<2>()).norm());
      max_turn_rad = std::max(max_turn_rad, std::abs(a.q[2] - initial[i].q[2]));
      max_speed_mps = std::max(max_speed_mps, a.q_dot.head<2>().norm());
    }
  }
  std::printf(
      "Bullet vs model over 10 s (dt 0.01 s, 10 Bullet substeps): max position deviation %.3e mm, "
      "max angle deviation %.3e mrad (robots travelled up to %.2f m, turned up to %.2f rad, "
      "speed up to %.2f m/s)\n",
      1e3 * max_position_m, 1e3 * max_angle_rad, max_travel_m, max_turn_rad, max_speed_mps);
  EXPECT_LT(max_position_m, 1e-3);
  EXPECT_LT(max_angle_rad, 1e-3);
  // The test is only worth something if the robots moved and turned substantially.
  EXPECT_GT(max_travel_m, 1.0);
  EXPECT_GT(max_turn_rad, 1.0);
}

TEST(BulletPlant, YawIsUnwrappedContinuously) {
  const OmniParams p;
  RobotState s0 = At(0, 0, 3.0);
  s0.q_dot = Vec3(0, 0, 20.0);  // about 3 turns per second
  BulletPlant bullet({p}, {s0}, BulletConfig{});
  ModelPlant model({p}, {s0}, 10);
  const std::vector<Vec3> tau(1, Vec3::Zero()), psi(1, Vec3::Zero());
  double previous = s0.q[2];
  for (int k = 0; k < 200; ++k) {
    bullet.Step(tau, psi, kDt);
    model.Step(tau, psi, kDt);
    EXPECT_NEAR(bullet.state(0).q[2] - previous, 20.0 * kDt, 1e-9);
    previous = bullet.state(0).q[2];
  }
  EXPECT_NEAR(bullet.state(0).q[2], 3.0 + 40.0, 1e-6);
  EXPECT_NEAR(bullet.state(0).q[2], model.state(0).q[2], 1e-6);
}

// A scene with everything in it: contacts, obstacles, friction, a platform.
BulletConfig BusyConfig() {
  BulletConfig config;
  config.viscous_friction_n_s_per_m = 0.5;
  config.coulomb_friction_n = 0.3;
  config.angular_viscous_friction_nm_s_per_rad = 0.002;
  config.angular_coulomb_friction_nm = 0.001;
  config.platforms.push_back({-1.0, 0.5, -1.0, 1.0, 0.17, 0.0});
  config.obstacles.push_back({1.2, 0.1, 0.2});
  return config;
}

void RunBusyScene(BulletPlant& plant, int steps) {
  std::vector<Vec3> tau(plant.size()), psi(plant.size(), Vec3(0.1, 0.0, 0.0));
  for (int k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i < plant.size(); ++i) {
      // Push everyone towards the origin, where they jostle.
      const RobotState& s = plant.state(i);
      const Vec3 force(-4.0 * s.q[0], -4.0 * s.q[1], 0.05 * std::sin(0.1 * k));
      tau[i] = TorquesFor(OmniParams{}, s.q[2], force);
      control::SaturateTorques(tau[i], 1.4);
    }
    plant.Step(tau, psi, kDt);
  }
}

TEST(BulletPlant, IsBitForBitDeterministic) {
  const std::vector<OmniParams> robots(5);
  const std::vector<RobotState> initial = {At(-1, -1, 0.1), At(1, -1, 0.2), At(1, 1, 0.3),
                                           At(-1, 1, 0.4), At(0, 1.8, 0.5)};
  BulletPlant a(robots, initial, BusyConfig());
  BulletPlant b(robots, initial, BusyConfig());
  RunBusyScene(a, 400);
  RunBusyScene(b, 400);
  for (std::size_t i = 0; i < robots.size(); ++i) {
    EXPECT_EQ(std::memcmp(&a.state(i), &b.state(i), sizeof(RobotState)), 0) << "robot " << i;
    EXPECT_EQ(a.state(i).q, b.state(i).q);
    EXPECT_EQ(a.state(i).q_dot, b.state(i).q_dot);
  }
}

TEST(BulletPlant, SlidesDownTenDegreePlatformAndNotOutside) {
  const OmniParams p;
  const double tilt = 10.0 * control::kPi / 180.0;
  BulletConfig config;
  config.platforms.push_back({-5.0, 5.0, -5.0, 5.0, tilt, 0.0});                  // rising along +x
  config.platforms.push_back({-5.0, 5.0, 10.0, 20.0, tilt, 0.5 * control::kPi});  // along +y
  BulletPlant plant({p, p, p}, {At(0, 0, 0.7), At(20, 0), At(0, 15)}, config);
  const std::vector<Vec3> tau(3, Vec3::Zero()), psi(3, Vec3::Zero());
  for (int k = 0; k < 100; ++k) plant.Step(tau, psi, kDt);
  const double t = 1.0;
  // Gravity pulls the robot's mass m; wheel inertia (in M11) makes it a little slower.
  const double expected = p.mass_kg * 9.81 * std::sin(tilt) / control::MassDiagonal(p)[0];
  const double measured = -plant.state(0).q_dot[0] / t;
  std::printf(
      "downhill acceleration %.5f m/s^2 (m g sin(10 deg) / M11 = %.5f, g sin(10 deg) = "
      "%.5f)\n",
      measured, expected, 9.81 * std::sin(tilt));
  EXPECT_NEAR(measured, expected, 1e-9 * expected);
  EXPECT_NEAR(measured, 9.81 * std::sin(tilt), 0.03 * 9.81 * std::sin(tilt));
  EXPECT_NEAR(plant.state(0).q[0], -0.5 * expected * t * t, 1e-9);
  EXPECT_NEAR(plant.state(0).q[1], 0.0, 1e-12);
  EXPECT_NEAR(plant.state(0).q[2], 0.7, 1e-12);  // no torque about z from the slope
  // Outside any platform: at rest.
  EXPECT_EQ(plant.state(1).q, Vec3(20, 0, 0));
  EXPECT_EQ(plant.state(1).q_dot, Vec3::Zero());
  // The second platform rises along +y.
  EXPECT_NEAR(plant.state(2).q[0], 0.0, 1e-12);
  EXPECT_NEAR(plant.state(2).q[1], 15.0 - 0.5 * expected * t * t, 1e-9);
}

TEST(BulletPlant, LeavingThePlatformStopsTheAcceleration) {
  const OmniParams p;
  BulletConfig config;
  config.platforms.push_back({0.0, 1.0, -1.0, 1.0, 0.2, 0.0});
  BulletPlant plant({p}, {At(0.5, 0.0)}, config);
  const std::vector<Vec3> tau(1, Vec3::Zero()), psi(1, Vec3::Zero());
  for (int k = 0; k < 200; ++k) plant.Step(tau, psi, kDt);
  ASSERT_LT(plant.state(0).q[0], 0.0);
  const double v = plant.state(0).q_dot[0];
  for (int k = 0; k < 100; ++k) plant.Step(tau, psi, kDt);
  EXPECT_EQ(plant.state(0).q_dot[0], v);  // flat ground, frictionless: constant velocity
}

TEST(BulletPlant, ViscousFrictionDecaysVelocityExponentially) {
  const OmniParams p;
  const double m11 = control::MassDiagonal(p)[0], m33 = control::MassDiagonal(p)[2];
  BulletConfig config;
  config.viscous_friction_n_s_per_m = 3.0;
  config.angular_viscous_friction_nm_s_per_rad = 0.01;
  RobotState s0 = At(0, 0);
  s0.q_dot = Vec3(0.6, -0.3, 2.0);
  BulletPlant plant({p}, {s0}, config);
  const std::vector<Vec3> tau(1, Vec3::Zero()), psi(1, Vec3::Zero());
  for (int k = 1; k <= 200; ++k) {
    plant.Step(tau, psi, kDt);
    const double t = k * kDt;
    const Vec3& v = plant.state(0).q_dot;
    const double linear = std::exp(-3.0 * t / m11), angular = std::exp(-0.01 * t / m33);
    EXPECT_NEAR(v[0], 0.6 * linear, 1e-9 * 0.6 * linear);
    EXPECT_NEAR(v[1], -0.3 * linear, 1e-9 * 0.3 * linear);
    EXPECT_NEAR(v[2], 2.0 * angular, 1e-9 * 2.0 * angular);
  }
  const double rate = -std::log(plant.state(0).q_dot[0] / 0.6) / 2.0;
  std::printf("viscous decay rate %.5f 1/s, expected c / M11 = %.5f 1/s\n", rate, 3.0 / m11);
  EXPECT_NEAR(rate, 3.0 / m11, 1e-9 * 3.0 / m11);
}

TEST(BulletPlant, CoulombFrictionStopsASlidingRobot) {
  const OmniParams p;
  const double m11 = control::MassDiagonal(p)[0];
  BulletConfig config;
  config.coulomb_friction_n = 2.0;
  config.angular_coulomb_friction_nm = 0.01;
  RobotState s0 = At(0, 0);
  s0.q_dot = Vec3(0.4, 0.3, 1.5);  // 0.5 m/s along (0.8, 0.6)
  BulletPlant plant({p}, {s0}, config);
  const std::vector<Vec3> tau(1, Vec3::Zero()), psi(1, Vec3::Zero());
  for (int k = 0; k < 150; ++k) plant.Step(tau, psi, kDt);
  const RobotState& s = plant.state(0);
  EXPECT_EQ(s.q_dot, Vec3::Zero());  // stopped, exactly: no chatter around zero
  // Constant deceleration mu / M11 along the initial direction: d = M11 v0^2 / (2 mu).
  const double distance = m11 * 0.25 / (2.0 * 2.0);
  EXPECT_NEAR(s.q[0], 0.8 * distance, 2e-3);
  EXPECT_NEAR(s.q[1], 0.6 * distance, 2e-3);
  const Vec3 stopped = s.q;
  for (int k = 0; k < 100; ++k) plant.Step(tau, psi, kDt);
  EXPECT_EQ(plant.state(0).q, stopped);
}

TEST(BulletPlant, CoulombFrictionHoldsAgainstASmallerForce) {
  const OmniParams p;
  BulletConfig config;
  config.coulomb_friction_n = 2.0;
  config.platforms.push_back({-5.0, 5.0, -5.0, 5.0, 0.05, 0.0});  // pull 0.89 N < 2 N
  BulletPlant plant({p, p}, {At(0, 0), At(2, 0)}, config);
  const std::vector<Vec3> tau = {Vec3::Zero(), TorquesFor(p, 0.0, Vec3(5.0, 0, 0))};
  const std::vector<Vec3> psi(2, Vec3::Zero());
  for (int k = 0; k < 100; ++k) plant.Step(tau, psi, kDt);
  EXPECT_EQ(plant.state(0).q, Vec3(0, 0, 0));
  EXPECT_GT(plant.state(1).q[0], 2.3);  // 5 N > 2 N + pull: it moves
}

TEST(BulletPlant, RobotsDoNotInterpenetrate) {
  const OmniParams p;
  BulletConfig config;
  config.obstacles.push_back({0.0, 3.0, 0.25});
  BulletPlant plant({p, p, p}, {At(-1.0, 0.0), At(1.0, 0.02), At(0.0, 2.0)}, config);
  const std::vector<Vec3> psi(3, Vec3::Zero());
  std::vector<Vec3> tau(3);
  const double r = config.robot_radius_m;
  double min_robot_distance = 1e9, min_obstacle_distance = 1e9;
  for (int k = 0; k < 400; ++k) {
    // Robots 0 and 1 pushed into each other with 8 N, robot 2 into the obstacle.
    const RobotState& a = plant.state(0);
    const RobotState& b = plant.state(1);
    const RobotState& c = plant.state(2);
    const Vec3 ab(b.q[0] - a.q[0], b.q[1] - a.q[1], 0.0);
    tau[0] = TorquesFor(p, a.q[2], 8.0 * ab.normalized());
    tau[1] = TorquesFor(p, b.q[2], -8.0 * ab.normalized());
    tau[2] = TorquesFor(p, c.q[2], Vec3(0.0, 8.0, 0.0));
    plant.Step(tau, psi, kDt);
    min_robot_distance = std::min(min_robot_distance,
                                  (plant.state(1).q.head<2>() - plant.state(0).q.head<2>()).norm());
    min_obstacle_distance = std::min(
        min_obstacle_distance, (plant.state(2).q.head<2>() - Eigen::Vector2d(0.0, 3.0)).norm());
  }
  std::printf("closest approach: robots %.7f m (2 r = %.3f m), robot-obstacle %.7f m (%.3f m)\n",
              min_robot_distance, 2 * r, min_obstacle_distance, r + 0.25);
  EXPECT_GT(min_robot_distance, 2.0 * r - 5e-3);
  EXPECT_GT(min_obstacle_distance, r + 0.25 - 5e-3);
  // Pressed together at rest: the velocities say so too.
  std::printf("speeds while pressed: %.3e %.3e %.3e m/s\n", plant.state(0).q_dot.norm(),
              plant.state(1).q_dot.norm(), plant.state(2).q_dot.norm());
  for (std::size_t i = 0; i < 3; ++i) EXPECT_LT(plant.state(i).q_dot.head<2>().norm(), 1e-5);
  // They did collide, and are still pressed together.
  EXPECT_LT((plant.state(1).q.head<2>() - plant.state(0).q.head<2>()).norm(), 2.0 * r + 5e-3);
  EXPECT_LT((plant.state(2).q.head<2>() - Eigen::Vector2d(0.0, 3.0)).norm(), r + 0.25 + 5e-3);
}

TEST(BulletPlant, InactiveRobotAtRestGetsNoTorque) {
  const OmniParams p;
  BulletPlant plant({p, p}, {At(0, 0), At(5, 0)}, BulletConfig{});
  plant.SetActive(1, false);
  EXPECT_TRUE(plant.active(0));
  EXPECT_FALSE(plant.active(1));
  const std::vector<Vec3> tau(2, Vec3(0.3, -0.2, 0.1)), psi(2, Vec3::Zero());
  for (int k = 0; k < 50; ++k) plant.Step(tau, psi, kDt);
  EXPECT_GT(plant.state(0).q_dot.norm(), 0.1);
  EXPECT_EQ(plant.state(1).q, Vec3(5, 0, 0));
  EXPECT_EQ(plant.state(1).q_dot, Vec3::Zero());
  plant.SetActive(1, true);
  plant.Step(tau, psi, kDt);
  EXPECT_GT(plant.state(1).q_dot.norm(), 0.0);
}

// Out of the convoy (ROLE_OUT) means "brake to standstill and hold": an inactive robot moving
// at 0.5 m/s under a constant disturbance psi comes to rest and then creeps at about
// |psi| dt, while a robot given zero torque (what an inactive one used to get) coasts and drifts.
TEST(BulletPlant, InactiveRobotBrakesToStandstillAndHoldsUnderPsi) {
  testing::ExpectInactiveRobotBrakesToStandstillAndHolds(
      [](std::vector<OmniParams> params, std::vector<RobotState> states) {
        return BulletPlant(params, states, BulletConfig{});
      });
}

TEST(BulletPlant, NonFiniteInputsAreZeroedAndCounted) {
  const OmniParams p;
  BulletPlant plant({p}, {At(0, 0)}, BulletConfig{});
  const std::vector<Vec3> tau(1, Vec3(NAN, 0.0, 0.0)), psi(1, Vec3(0.0, 0.0, -INFINITY));
  plant.Step(tau, psi, kDt);
  EXPECT_EQ(plant.nonfinite_input_count(), 2u);
  EXPECT_EQ(plant.state(0).q, Vec3::Zero());
}

std::string Rejection(const BulletConfig& config) {
  try {
    config.Validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(BulletConfig, ValidateRejectsBadValuesWithExpectedGot) {
  EXPECT_EQ(Rejection(BulletConfig{}), "");
  BulletConfig c;
  c.substeps = 0;
  EXPECT_NE(Rejection(c).find("substeps: expected"), std::string::npos) << Rejection(c);
  c = BulletConfig{};
  c.coulomb_friction_n = -1.0;
  EXPECT_NE(Rejection(c).find("coulomb_friction_n: expected a friction force >= 0, got -1"),
            std::string::npos)
      << Rejection(c);
  c = BulletConfig{};
  c.platforms.push_back({1.0, 0.0, 0.0, 1.0, 0.1, 0.0});
  EXPECT_NE(Rejection(c).find("platforms[0].x_max_m: expected"), std::string::npos);
  c = BulletConfig{};
  c.platforms.push_back({0.0, 1.0, 0.0, 1.0, 2.0, 0.0});
  EXPECT_NE(Rejection(c).find("platforms[0].tilt_rad: expected"), std::string::npos);
  c = BulletConfig{};
  c.obstacles.push_back({0.0, 0.0, 0.0});
  EXPECT_NE(Rejection(c).find("obstacles[0].radius_m: expected"), std::string::npos);
  c = BulletConfig{};
  c.robot_radius_m = NAN;
  EXPECT_NE(Rejection(c).find("robot_radius_m: expected"), std::string::npos);
}

// Just inside and just outside a limit.
double Below(double limit) { return std::nextafter(limit, -INFINITY); }
double Above(double limit) { return std::nextafter(limit, INFINITY); }

TEST(BulletConfig, PlatformValidateBothSidesOfEachLimit) {
  using Platform = BulletConfig::Platform;
  const Platform unit{0.0, 1.0, 0.0, 1.0, 0.0, 0.0};
  EXPECT_EQ(Validated(unit).field, "");
  Platform p = unit;
  p.x_max_m = p.x_min_m;
  EXPECT_EQ(Validated(p).field, "x_max_m");
  EXPECT_EQ(Validated(p).problem, "expected x_max_m > x_min_m = 0 m, got 0 m");
  p.x_max_m = Above(p.x_min_m);
  EXPECT_EQ(Validated(p).field, "");
  p = unit;
  p.y_min_m = 2.0;
  EXPECT_EQ(Validated(p).field, "y_max_m");
  p.y_max_m = Above(2.0);
  EXPECT_EQ(Validated(p).field, "");

  // The tilt limit, pi/4, on both sides and both signs; the paper's 10 deg is well inside.
  ASSERT_DOUBLE_EQ(Platform::kMaxAbsTiltRad, control::kPi / 4.0);
  for (const double sign : {1.0, -1.0}) {
    p = unit;
    p.tilt_rad = sign * Below(Platform::kMaxAbsTiltRad);
    EXPECT_EQ(Validated(p).field, "") << p.tilt_rad;
    p.tilt_rad = sign * Platform::kMaxAbsTiltRad;
    EXPECT_EQ(Validated(p).field, "tilt_rad") << p.tilt_rad;
    p.tilt_rad = sign * Above(Platform::kMaxAbsTiltRad);
    EXPECT_EQ(Validated(p).field, "tilt_rad") << p.tilt_rad;
  }
  p.tilt_rad = 10.0 * control::kPi / 180.0;
  EXPECT_EQ(Validated(p).field, "");
  p.tilt_rad = 1.0;
  EXPECT_EQ(Validated(p).problem,
            "expected |tilt_rad| < pi/4 (45 deg), got 1 rad (57.2957795131 deg)");
  EXPECT_EQ(Validated(p).what,
            "BulletConfig::Platform.tilt_rad: expected |tilt_rad| < pi/4 (45 deg), got 1 rad "
            "(57.2957795131 deg)");
  p.tilt_rad = NAN;
  EXPECT_EQ(Validated(p).problem, "expected a finite number, got nan");

  p = unit;
  p.uphill_heading_rad = 100.0;  // any direction
  EXPECT_EQ(Validated(p).field, "");
  p.uphill_heading_rad = INFINITY;
  EXPECT_EQ(Validated(p).field, "uphill_heading_rad");
}

TEST(BulletConfig, ObstacleValidateBothSidesOfEachLimit) {
  BulletConfig::Obstacle o{-3.0, 2.0, 0.0};
  EXPECT_EQ(Validated(o).field, "radius_m");
  EXPECT_EQ(Validated(o).problem, "expected a radius > 0, got 0");
  o.radius_m = Above(0.0);
  EXPECT_EQ(Validated(o).field, "");
  o.radius_m = -0.2;
  EXPECT_EQ(Validated(o).field, "radius_m");
  o = {NAN, 0.0, 0.2};
  EXPECT_EQ(Validated(o).field, "x_m");
  o = {0.0, -INFINITY, 0.2};
  EXPECT_EQ(Validated(o).field, "y_m");
}

TEST(BulletConfig, ValidateNamesTheOffendingFieldOnBothSidesOfEachLimit) {
  BulletConfig c;
  EXPECT_EQ(Validated(c).field, "");
  for (const int substeps : {1, kMaxSubsteps}) {
    c.substeps = substeps;
    EXPECT_EQ(Validated(c).field, "") << substeps;
  }
  for (const int substeps : {0, kMaxSubsteps + 1}) {
    c.substeps = substeps;
    EXPECT_EQ(Validated(c).field, "substeps") << substeps;
  }
  EXPECT_EQ(Validated(c).problem, "expected 1 to 100000 substeps per step, got 100001");

  // Gravity and the frictions may be 0, not below.
  double BulletConfig::*const non_negative[] = {
      &BulletConfig::gravity_mps2, &BulletConfig::viscous_friction_n_s_per_m,
      &BulletConfig::coulomb_friction_n, &BulletConfig::angular_viscous_friction_nm_s_per_rad,
      &BulletConfig::angular_coulomb_friction_nm};
  const char* non_negative_names[] = {"gravity_mps2", "viscous_friction_n_s_per_m",
                                      "coulomb_friction_n", "angular_viscous_friction_nm_s_per_rad",
                                      "angular_coulomb_friction_nm"};
  for (int i = 0; i < 5; ++i) {
    c = BulletConfig{};
    c.*non_negative[i] = 0.0;
    EXPECT_EQ(Validated(c).field, "") << non_negative_names[i];
    c.*non_negative[i] = Below(0.0);
    EXPECT_EQ(Validated(c).field, non_negative_names[i]);
  }
  // The robots' cylinder must have a size.
  c = BulletConfig{};
  c.robot_radius_m = 0.0;
  EXPECT_EQ(Validated(c).field, "robot_radius_m");
  c.robot_radius_m = Above(0.0);
  EXPECT_EQ(Validated(c).field, "");
  c.robot_height_m = 0.0;
  EXPECT_EQ(Validated(c).field, "robot_height_m");

  // A part's error is named by its place in the list.
  c = BulletConfig{};
  c.platforms = {{0.0, 1.0, 0.0, 1.0, 0.1, 0.0}, {0.0, 1.0, 0.0, 1.0, 0.9, 0.0}};
  EXPECT_EQ(Validated(c).field, "platforms[1].tilt_rad");
  EXPECT_EQ(Validated(c).problem, Validated(c.platforms[1]).problem);
  c = BulletConfig{};
  c.obstacles = {{0.0, 0.0, 0.1}, {1.0, 0.0, 0.1}, {2.0, 0.0, -1.0}};
  EXPECT_EQ(Validated(c).field, "obstacles[2].radius_m");
  EXPECT_EQ(Validated(c).what, "BulletConfig.obstacles[2].radius_m: expected a radius > 0, got -1");
}

TEST(BulletPlant, RejectsOverlappingStartAndSizeMismatch) {
  const OmniParams p;
  EXPECT_THROW(BulletPlant({p, p}, {At(0, 0), At(0.2, 0)}, BulletConfig{}), std::invalid_argument);
  BulletConfig with_obstacle;
  with_obstacle.obstacles.push_back({0.0, 0.0, 0.3});
  EXPECT_THROW(BulletPlant({p}, {At(0.3, 0)}, with_obstacle), std::invalid_argument);
  EXPECT_THROW(BulletPlant({p, p}, {At(0, 0)}, BulletConfig{}), std::invalid_argument);
  BulletConfig bad;
  bad.substeps = -3;
  EXPECT_THROW(BulletPlant({p}, {At(0, 0)}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace convoy::physics
