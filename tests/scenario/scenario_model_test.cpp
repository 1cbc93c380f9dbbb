// Disturbance evaluation, topology queries, robot_defaults inheritance and the loader's
// defaults for the optional blocks.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <variant>

#include "convoy/scenario/scenario.hpp"

namespace convoy::scenario {
namespace {

using control::kPi;
using control::Vec3;

void ExpectVec3Eq(const Vec3& actual, const Vec3& expected, double tolerance = 1e-12) {
  EXPECT_NEAR(actual[0], expected[0], tolerance);
  EXPECT_NEAR(actual[1], expected[1], tolerance);
  EXPECT_NEAR(actual[2], expected[2], tolerance);
}

std::string Text(const std::string& robots, const std::string& extra = "") {
  return "duration_s: 10\nleader_trajectory { lissajous {} }\n" + robots + extra;
}

// --- Disturbance::Evaluate ---------------------------------------------------------------------

TEST(ScenarioDisturbance, IsConstantPlusSinusoidsPerAxis) {
  Disturbance psi;
  psi.axis[0] = {1.5, {{2.0, 0.5, 0.1}, {-1.0, 3.0, kPi / 2}}};
  psi.axis[2] = {-0.25, {}};
  for (double t : {0.0, 0.7, 12.0}) {
    ExpectVec3Eq(psi.Evaluate(t),
                 Vec3(1.5 + 2.0 * std::sin(0.5 * t + 0.1) - std::cos(3.0 * t), 0.0, -0.25));
  }
}

TEST(ScenarioDisturbance, IsZeroOutsideItsWindow) {
  Disturbance psi;
  psi.axis[1] = {2.0, {{1.0, 1.0, 0.0}}};
  psi.start_s = 5.0;
  psi.end_s = 28.0;
  ExpectVec3Eq(psi.Evaluate(4.999), Vec3::Zero());
  ExpectVec3Eq(psi.Evaluate(5.0), Vec3(0.0, 2.0 + std::sin(5.0), 0.0));
  ExpectVec3Eq(psi.Evaluate(27.9), Vec3(0.0, 2.0 + std::sin(27.9), 0.0));
  ExpectVec3Eq(psi.Evaluate(28.0), Vec3::Zero());
  ExpectVec3Eq(psi.Evaluate(-1.0), Vec3::Zero());
}

TEST(ScenarioDisturbance, DefaultIsZeroForever) {
  const Disturbance psi;
  for (double t : {0.0, 1.0, 1e6}) ExpectVec3Eq(psi.Evaluate(t), Vec3::Zero());
}

TEST(ScenarioDisturbance, LoadedWindowAndTerms) {
  const auto s = ParseScenario(
      Text("robot { id: 1 initial_pose {}\n"
           "  disturbance { start_s: 5 end_s: 28\n"
           "    x_mps2 { constant: 1 term { amplitude: 2 omega_rad_s: 0.5 phase_rad: 1 } }\n"
           "    theta_rad_s2 { term { amplitude: 3 omega_rad_s: 1 } term { amplitude: 1 } }\n"
           "  } }\n"),
      "window.pbtxt");
  const Disturbance& psi = s.Robot(1).disturbance;
  EXPECT_DOUBLE_EQ(psi.start_s, 5.0);
  EXPECT_DOUBLE_EQ(psi.end_s, 28.0);
  ExpectVec3Eq(psi.Evaluate(1.0), Vec3::Zero());
  ExpectVec3Eq(psi.Evaluate(10.0),
               Vec3(1 + 2 * std::sin(0.5 * 10 + 1), 0.0, 3 * std::sin(10.0) + 0.0));
}

// --- Topology ----------------------------------------------------------------------------------

TEST(ScenarioTopology, ChainInAnyFileOrderIsLeadersFirst) {
  const auto s = ParseScenario(Text("robot { id: 3 leader_id: 2 initial_pose { x_m: 2 } }\n"
                                    "robot { id: 1 initial_pose { x_m: 0 } }\n"
                                    "robot { id: 2 leader_id: 1 initial_pose { x_m: 1 } }\n"),
                               "chain.pbtxt");
  EXPECT_EQ(s.RootId(), 1);
  EXPECT_EQ(s.TopologicalOrder(), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(s.FollowersOf(1), std::vector<int>{2});
  EXPECT_EQ(s.FollowersOf(3), std::vector<int>{});
  // Robots stay in file order.
  EXPECT_EQ(s.robots[0].id, 3);
  EXPECT_EQ(s.robots[1].id, 1);
}

TEST(ScenarioTopology, TreeIsBreadthFirstFromTheRoot) {
  // 1 leads 2 and 3; 2 leads 4 and 6; 3 leads 5.
  const auto s = ParseScenario(Text("robot { id: 5 leader_id: 3 initial_pose { x_m: 5 } }\n"
                                    "robot { id: 4 leader_id: 2 initial_pose { x_m: 4 } }\n"
                                    "robot { id: 1 leader_id: 0 initial_pose { x_m: 1 } }\n"
                                    "robot { id: 3 leader_id: 1 initial_pose { x_m: 3 } }\n"
                                    "robot { id: 2 leader_id: 1 initial_pose { x_m: 2 } }\n"
                                    "robot { id: 6 leader_id: 2 initial_pose { x_m: 6 } }\n"),
                               "tree.pbtxt");
  EXPECT_EQ(s.RootId(), 1);
  EXPECT_FALSE(s.Robot(1).leader_id.has_value()) << "leader_id 0 means none";
  EXPECT_EQ(s.FollowersOf(1), (std::vector<int>{3, 2}));
  EXPECT_EQ(s.FollowersOf(2), (std::vector<int>{4, 6}));
  const std::vector<int> order = s.TopologicalOrder();
  EXPECT_EQ(order, (std::vector<int>{1, 3, 2, 5, 4, 6}));
  for (const RobotConfig& robot : s.robots) {
    if (robot.IsRoot()) continue;
    const auto position = [&](int id) { return std::find(order.begin(), order.end(), id); };
    EXPECT_LT(position(*robot.leader_id), position(robot.id)) << "robot " << robot.id;
  }
}

TEST(ScenarioTopology, UnknownRobotIdThrowsOutOfRange) {
  const auto s = ParseScenario(Text("robot { id: 1 initial_pose {} }\n"), "one.pbtxt");
  EXPECT_EQ(s.TopologicalOrder(), std::vector<int>{1});
  EXPECT_THROW(s.Robot(2), std::out_of_range);
}

// --- robot_defaults ----------------------------------------------------------------------------

TEST(ScenarioDefaults, RobotDefaultsApplyToRobotsWithoutTheBlock) {
  const auto s = ParseScenario(
      Text("robot { id: 1 initial_pose {} }\n"
           "robot { id: 2 leader_id: 1 initial_pose { x_m: -1 }\n"
           "  model { torque_limit_nm: 2 }\n"
           "  formation { alpha_rad: 0.5 theta_oscillation { amplitude: 0.1 omega_rad_s: 2 } }\n"
           "  disturbance {} }\n"
           "robot { id: 3 leader_id: 2 initial_pose { x_m: -2 } }\n",
           "robot_defaults {\n"
           "  model { mass_kg: 2.5 body_inertia_kgm2: 0.01 }\n"
           "  formation { d_m: 0.6 }\n"
           "  disturbance { x_mps2 { constant: 1 } }\n"
           "}\n"),
      "defaults.pbtxt");
  const control::OmniParams paper;
  // Robot 1: everything from robot_defaults, the rest from the paper.
  const RobotConfig& r1 = s.Robot(1);
  EXPECT_DOUBLE_EQ(r1.model.mass_kg, 2.5);
  EXPECT_DOUBLE_EQ(r1.model.body_inertia_kgm2, 0.01);
  EXPECT_DOUBLE_EQ(r1.model.wheel_radius_m, paper.wheel_radius_m);
  EXPECT_DOUBLE_EQ(r1.model.torque_limit_nm, paper.torque_limit_nm);
  ExpectVec3Eq(r1.formation.offset, Vec3(0.6, kPi / 4, 0.0));
  ExpectVec3Eq(r1.disturbance.Evaluate(3.0), Vec3(1.0, 0.0, 0.0));
  // Robot 2: model and formation merge field by field over robot_defaults; its own
  // disturbance block replaces the default one as a whole (here: no disturbance).
  const RobotConfig& r2 = s.Robot(2);
  EXPECT_DOUBLE_EQ(r2.model.mass_kg, 2.5);
  EXPECT_DOUBLE_EQ(r2.model.torque_limit_nm, 2.0);
  ExpectVec3Eq(r2.formation.offset, Vec3(0.6, 0.5, 0.0));
  ExpectVec3Eq(r2.formation.amplitude, Vec3(0.0, 0.0, 0.1));
  ExpectVec3Eq(r2.formation.omega_rad_s, Vec3(0.0, 0.0, 2.0));
  ExpectVec3Eq(r2.disturbance.Evaluate(3.0), Vec3::Zero());
  // Robot 3: like robot 1.
  const RobotConfig& r3 = s.Robot(3);
  EXPECT_DOUBLE_EQ(r3.model.mass_kg, 2.5);
  ExpectVec3Eq(r3.formation.offset, Vec3(0.6, kPi / 4, 0.0));
  ExpectVec3Eq(r3.disturbance.Evaluate(3.0), Vec3(1.0, 0.0, 0.0));
}

TEST(ScenarioDefaults, AbsentBlocksAreThePapersValues) {
  const auto s = ParseScenario(Text("robot { id: 1 initial_pose { x_m: 0.5 y_m: -0.5 } }\n"),
                               "some/dir/minimal.pbtxt");
  EXPECT_EQ(s.name, "minimal") << "name defaults to the file's stem";
  EXPECT_DOUBLE_EQ(s.step_s, 0.01);
  EXPECT_EQ(s.StepCount(), 1000);
  EXPECT_EQ(s.world.substeps, 10);
  const control::OmniParams paper;
  EXPECT_DOUBLE_EQ(s.Robot(1).model.mass_kg, paper.mass_kg);
  ExpectVec3Eq(s.Robot(1).initial_pose, Vec3(0.5, -0.5, 0.0));
  ExpectVec3Eq(s.Robot(1).disturbance.Evaluate(1.0), Vec3::Zero());
  const ControllerConfig& c = s.controller;
  EXPECT_EQ(c.kind, control::ControllerKind::kAdrc);
  ExpectVec3Eq(c.leader_adrc.kp, Vec3(225, 225, 100));
  ExpectVec3Eq(c.follower_adrc.kd, Vec3(72, 60, 60));
  ExpectVec3Eq(c.follower_sliding_mode.k, Vec3::Constant(30));
  ExpectVec3Eq(c.follower_observer.w, Vec3::Constant(60));
  ExpectVec3Eq(c.leader_observer.z, Vec3::Constant(2));
  EXPECT_EQ(s.plant.mode, PlantConfig::Mode::kLockstep);
  EXPECT_DOUBLE_EQ(s.plant.lockstep_deadline_ms, 100);
  EXPECT_DOUBLE_EQ(s.plant.torque_timeout_ms, 100);
  EXPECT_DOUBLE_EQ(s.world.gravity_mps2, 9.81);
  EXPECT_DOUBLE_EQ(s.world.robot_radius_m, 0.15);
  EXPECT_DOUBLE_EQ(s.world.robot_height_m, 0.1);
  EXPECT_TRUE(s.world.platforms.empty());
  EXPECT_TRUE(s.world.obstacles.empty());
  EXPECT_EQ(s.sensor.seed, 1u);
  EXPECT_EQ(s.dds.domain_id, 0);
  EXPECT_EQ(s.dds.discovery, DdsConfig::Discovery::kAuto);
  EXPECT_EQ(s.dds.discovery_server, "127.0.0.1:11811");
  // Lissajous {} is the paper's curve.
  const auto& lissajous = std::get<control::Lissajous>(s.leader_trajectory);
  EXPECT_DOUBLE_EQ(lissajous.omega_x_rad_s, 2 * kPi / 30);
  EXPECT_DOUBLE_EQ(lissajous.omega_y_rad_s, 4 * kPi / 30);
}

TEST(ScenarioDefaults, PartialControllerBlocksKeepTheOtherPaperGains) {
  const auto s = ParseScenario(Text("robot { id: 1 initial_pose {} }\n",
                                    "controller { type: SLIDING_MODE\n"
                                    "  observer_discretisation: FORWARD_EULER\n"
                                    "  leader_adrc { kd { x: 1 y: 2 theta: 3 } }\n"
                                    "  follower_observer { z { x: 1 y: 1 theta: 1 } } }\n"),
                               "partial.pbtxt");
  const ControllerConfig& c = s.controller;
  EXPECT_EQ(c.kind, control::ControllerKind::kSlidingMode);
  EXPECT_EQ(c.discretisation, control::Discretisation::kForwardEuler);
  ExpectVec3Eq(c.leader_adrc.kp, Vec3(225, 225, 100));
  ExpectVec3Eq(c.leader_adrc.kd, Vec3(1, 2, 3));
  ExpectVec3Eq(c.follower_observer.p, Vec3::Constant(120));
  ExpectVec3Eq(c.follower_observer.z, Vec3::Constant(1));
  ExpectVec3Eq(c.follower_observer.w, Vec3::Constant(60));
  const control::ControllerParams follower = FollowerParams(s, s.Robot(1));
  EXPECT_EQ(follower.kind, control::ControllerKind::kSlidingMode);
  EXPECT_EQ(follower.observer.angular_axis, (std::array<bool, 3>{false, true, true}));
}

// --- The distributed-system blocks -------------------------------------------------------------

TEST(ScenarioWorld, PlantPlatformsObstaclesSensorDdsAndFaultsLoad) {
  const auto s = ParseScenario(
      Text("robot { id: 1 initial_pose {} }\n"
           "robot { id: 2 leader_id: 1 initial_pose { x_m: 1 } }\n"
           "robot { id: 3 leader_id: 2 initial_pose { x_m: 2 } }\n",
           "plant { mode: REAL_TIME lockstep_deadline_ms: 20 torque_timeout_ms: 250\n"
           "  viscous_friction_n_s_per_m: 0.5\n"
           "  coulomb_friction_n: 0.1 angular_viscous_friction_nm_s_per_rad: 0.01\n"
           "  angular_coulomb_friction_nm: 0.002 gravity_mps2: 9.8\n"
           "  robot_radius_m: 0.12 robot_height_m: 0.2 }\n"
           "plant_substeps: 7\n"
           "inclined_platform { x_min_m: -1 x_max_m: 1 y_min_m: 0.5 y_max_m: 2\n"
           "  tilt_rad: 0.17453292519943295 uphill_heading_rad: 1.5707963267948966 }\n"
           "obstacle { x_m: 3 y_m: 4 radius_m: 0.2 }\n"
           "sensor { position_noise_stddev_m: 0.0005 angle_noise_stddev_rad: 0.001\n"
           "  latency_s: 0.005 seed: 42 }\n"
           "dds { domain_id: 232 profile: \"udp_only\" discovery: SERVER\n"
           "  discovery_server: \"10.0.0.1:11811\" }\n"
           "fault { at_s: 2 kill_agent: 2 }\n"
           "fault { at_s: 3 stop_agent { robot_id: 1 duration_s: 0.5 } }\n"
           "fault { at_s: 10 restart_agent: 2 }\n"),
      "world.pbtxt");
  EXPECT_EQ(s.plant.mode, PlantConfig::Mode::kRealTime);
  EXPECT_DOUBLE_EQ(s.plant.lockstep_deadline_ms, 20);
  EXPECT_DOUBLE_EQ(s.plant.torque_timeout_ms, 250);
  EXPECT_DOUBLE_EQ(s.world.viscous_friction_n_s_per_m, 0.5);
  EXPECT_DOUBLE_EQ(s.world.coulomb_friction_n, 0.1);
  EXPECT_DOUBLE_EQ(s.world.angular_viscous_friction_nm_s_per_rad, 0.01);
  EXPECT_DOUBLE_EQ(s.world.angular_coulomb_friction_nm, 0.002);
  EXPECT_DOUBLE_EQ(s.world.gravity_mps2, 9.8);
  EXPECT_DOUBLE_EQ(s.world.robot_radius_m, 0.12);
  EXPECT_DOUBLE_EQ(s.world.robot_height_m, 0.2);
  EXPECT_EQ(s.world.substeps, 7) << "plant_substeps";
  ASSERT_EQ(s.world.platforms.size(), 1u);
  EXPECT_DOUBLE_EQ(s.world.platforms[0].x_min_m, -1);
  EXPECT_DOUBLE_EQ(s.world.platforms[0].x_max_m, 1);
  EXPECT_DOUBLE_EQ(s.world.platforms[0].y_min_m, 0.5);
  EXPECT_DOUBLE_EQ(s.world.platforms[0].y_max_m, 2);
  EXPECT_DOUBLE_EQ(s.world.platforms[0].tilt_rad, 10 * kPi / 180);
  EXPECT_DOUBLE_EQ(s.world.platforms[0].uphill_heading_rad, kPi / 2);
  ASSERT_EQ(s.world.obstacles.size(), 1u);
  EXPECT_DOUBLE_EQ(s.world.obstacles[0].x_m, 3);
  EXPECT_DOUBLE_EQ(s.world.obstacles[0].y_m, 4);
  EXPECT_DOUBLE_EQ(s.world.obstacles[0].radius_m, 0.2);
  EXPECT_DOUBLE_EQ(s.sensor.position_noise_stddev_m, 0.0005);
  EXPECT_DOUBLE_EQ(s.sensor.angle_noise_stddev_rad, 0.001);
  EXPECT_DOUBLE_EQ(s.sensor.latency_s, 0.005);
  EXPECT_EQ(s.sensor.seed, 42u);
  EXPECT_EQ(s.dds.domain_id, 232);
  EXPECT_EQ(s.dds.profile, "udp_only");
  EXPECT_EQ(s.dds.discovery, DdsConfig::Discovery::kServer);
  EXPECT_EQ(s.dds.discovery_server, "10.0.0.1:11811");
  ASSERT_EQ(s.faults.size(), 3u);
  EXPECT_EQ(s.faults[0].kind, Fault::Kind::kKill);
  EXPECT_EQ(s.faults[0].robot_id, 2);
  EXPECT_EQ(s.faults[1].kind, Fault::Kind::kStop);
  EXPECT_EQ(s.faults[1].robot_id, 1) << "pausing the root is allowed, killing it is not (yet)";
  EXPECT_DOUBLE_EQ(s.faults[1].duration_s, 0.5);
  EXPECT_EQ(s.faults[2].kind, Fault::Kind::kRestart);
  EXPECT_DOUBLE_EQ(s.faults[2].at_s, 10);
}

TEST(ScenarioWorld, OtherTrajectoriesLoad) {
  const std::string robots = "robot { id: 1 initial_pose {} }\n";
  const auto circle = ParseScenario(
      "duration_s: 1\nleader_trajectory { circle { radius_m: 0.5 center_x_m: 1 } }\n" + robots,
      "circle.pbtxt");
  const auto& c = std::get<control::Circle>(circle.leader_trajectory);
  EXPECT_DOUBLE_EQ(c.radius_m, 0.5);
  EXPECT_DOUBLE_EQ(c.center_x_m, 1.0);
  EXPECT_DOUBLE_EQ(c.omega_rad_s, 2 * kPi / 30);

  const auto line = ParseScenario(
      "duration_s: 1\nleader_trajectory { line { start { x_m: 1 } velocity { y_mps: 0.2 } } }\n" +
          robots,
      "line.pbtxt");
  ExpectVec3Eq(control::Evaluate(line.leader_trajectory, 2.0).q, Vec3(1.0, 0.4, 0.0));

  const auto waypoints = ParseScenario(
      "duration_s: 1\nleader_trajectory { waypoints { point { t_s: 0 }\n"
      "  point { t_s: 4 x_m: 1 y_m: 2 theta_rad: 0.5 } } }\n" +
          robots,
      "waypoints.pbtxt");
  ExpectVec3Eq(control::Evaluate(waypoints.leader_trajectory, 4.0).q, Vec3(1.0, 2.0, 0.5));
}

}  // namespace
}  // namespace convoy::scenario
