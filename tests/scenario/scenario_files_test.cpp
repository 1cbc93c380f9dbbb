// The scenario files in deploy/scenarios load and hold the paper's values
// (shared/paper/equations.md, "Section 5.1 scenario").
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <variant>

#include "convoy/control/controller.hpp"
#include "convoy/control/formation.hpp"
#include "convoy/control/trajectory.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::scenario {
namespace {

using control::kPi;
using control::Vec3;

const std::filesystem::path kScenarioDir = CONVOY_SCENARIO_DIR;

Scenario Load(const char* file) { return LoadScenario(kScenarioDir / file); }

void ExpectVec3Eq(const Vec3& actual, const Vec3& expected, double tolerance = 1e-12) {
  EXPECT_NEAR(actual[0], expected[0], tolerance);
  EXPECT_NEAR(actual[1], expected[1], tolerance);
  EXPECT_NEAR(actual[2], expected[2], tolerance);
}

// Section 5.1, as printed (minus read where an operator was lost).
Vec3 PaperLeaderDisturbance(double t) {
  return Vec3(4 + std::cos(0.2 * t), 2 + 3 * std::sin(0.2 * t), 2 - 3 * std::sin(0.2 * t));
}
Vec3 PaperFollowerDisturbance(double t) {
  return Vec3(4 + std::sin(0.2 * t), 2 - 3 * std::cos(0.2 * t), 2 + 3 * std::cos(0.2 * t));
}

void ExpectPaperRobotModel(const control::OmniParams& model) {
  EXPECT_DOUBLE_EQ(model.mass_kg, 1.82);
  EXPECT_DOUBLE_EQ(model.wheel_radius_m, 0.03);
  EXPECT_DOUBLE_EQ(model.wheel_offset_rad, kPi / 6);
  EXPECT_DOUBLE_EQ(model.center_to_wheel_m, 0.11);
  EXPECT_DOUBLE_EQ(model.wheel_inertia_kgm2, 3.06e-5);
  EXPECT_DOUBLE_EQ(model.body_inertia_kgm2, 0.0071);
  EXPECT_DOUBLE_EQ(model.torque_limit_nm, 1.4);
}

void ExpectPaperLissajous(const control::Trajectory& trajectory) {
  ASSERT_TRUE(std::holds_alternative<control::Lissajous>(trajectory));
  const double w = 2 * kPi / 30;
  for (double t : {0.0, 3.3, 17.0, 42.5, 60.0}) {
    const control::Reference r = control::Evaluate(trajectory, t);
    ExpectVec3Eq(r.q, Vec3(std::cos(w * t), std::sin(2 * w * t), 0.0));
  }
}

void ExpectPaperFormation(const control::FormationReference& formation) {
  for (double t : {0.0, 10.0, 33.3}) {
    ExpectVec3Eq(control::Evaluate(formation, t), Vec3(0.4, kPi / 4, 0.0));
  }
}

void ExpectPaperObservers(const ControllerConfig& c) {
  ExpectVec3Eq(c.leader_observer.p, Vec3::Constant(120));
  ExpectVec3Eq(c.leader_observer.z, Vec3::Constant(2));
  ExpectVec3Eq(c.leader_observer.w, Vec3::Constant(30));
  ExpectVec3Eq(c.follower_observer.p, Vec3::Constant(120));
  ExpectVec3Eq(c.follower_observer.z, Vec3::Constant(3));
  ExpectVec3Eq(c.follower_observer.w, Vec3::Constant(60));
  EXPECT_EQ(c.discretisation, control::Discretisation::kExactZeroOrderHold);
}

void ExpectPaperAdrcGains(const ControllerConfig& c) {
  ExpectVec3Eq(c.leader_adrc.kp, Vec3(225, 225, 100));
  ExpectVec3Eq(c.leader_adrc.kd, Vec3(90, 90, 60));
  ExpectVec3Eq(c.follower_adrc.kp, Vec3(144, 100, 100));
  ExpectVec3Eq(c.follower_adrc.kd, Vec3(72, 60, 60));
}

void ExpectPaperDisturbances(const RobotConfig& leader, const RobotConfig& follower) {
  for (double t : {0.0, 1.3, 7.7, 15.0, 31.4, 59.99}) {
    ExpectVec3Eq(leader.disturbance.Evaluate(t), PaperLeaderDisturbance(t));
    ExpectVec3Eq(follower.disturbance.Evaluate(t), PaperFollowerDisturbance(t));
  }
}

TEST(ScenarioFiles, EveryShippedScenarioLoads) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kScenarioDir)) {
    if (entry.path().extension() != ".pbtxt") continue;
    SCOPED_TRACE(entry.path().string());
    EXPECT_NO_THROW({
      const Scenario scenario = LoadScenario(entry.path());
      EXPECT_EQ(scenario.name, entry.path().stem().string());
    });
    ++count;
  }
  EXPECT_GE(count, 3);
}

TEST(ScenarioFiles, PaperHilIsPaperSimThroughPwmBoardsInRealTime) {
  const Scenario hil = Load("paper-hil.pbtxt");
  const Scenario paper = Load("paper-sim.pbtxt");
  EXPECT_EQ(hil.plant.mode, PlantConfig::Mode::kRealTime);
  ASSERT_EQ(hil.robots.size(), paper.robots.size());
  for (std::size_t i = 0; i < hil.robots.size(); ++i) {
    SCOPED_TRACE(hil.robots[i].id);
    // The same convoy (the defaults it leaves out are the values paper-sim writes out)...
    EXPECT_EQ(hil.robots[i].id, paper.robots[i].id);
    EXPECT_EQ(hil.robots[i].leader_id, paper.robots[i].leader_id);
    EXPECT_EQ(hil.robots[i].initial_pose, paper.robots[i].initial_pose);
    EXPECT_EQ(hil.robots[i].model.mass_kg, paper.robots[i].model.mass_kg);
    EXPECT_EQ(hil.robots[i].model.torque_limit_nm, paper.robots[i].model.torque_limit_nm);
    EXPECT_EQ(hil.robots[i].formation.offset, paper.robots[i].formation.offset);
    for (double t_s : {0.0, 7.3, 31.0}) {
      EXPECT_EQ(hil.robots[i].disturbance.Evaluate(t_s), paper.robots[i].disturbance.Evaluate(t_s));
    }
    // ... each robot through a PWM board with Eq. 22's coefficients, taken from robot_defaults.
    ASSERT_TRUE(hil.robots[i].driver.has_value());
    EXPECT_EQ(hil.robots[i].driver->protocol, MotorDriverConfig::Protocol::kPwmFrames);
    EXPECT_TRUE(hil.robots[i].driver->devices.empty());
    EXPECT_DOUBLE_EQ(hil.robots[i].driver->gain_pwm_per_nm, 72.7802);
    EXPECT_DOUBLE_EQ(hil.robots[i].driver->dead_zone_pwm, 10.917);
    EXPECT_EQ(hil.robots[i].driver->max_pwm, 255);
    EXPECT_FALSE(paper.robots[i].driver.has_value());
  }
  EXPECT_EQ(hil.controller.kind, paper.controller.kind);
  EXPECT_EQ(hil.controller.follower_adrc.kp, paper.controller.follower_adrc.kp);
  EXPECT_EQ(hil.controller.follower_observer.w, paper.controller.follower_observer.w);
}

TEST(ScenarioFiles, PaperSimIsSection51) {
  const Scenario s = Load("paper-sim.pbtxt");
  EXPECT_EQ(s.name, "paper-sim");
  EXPECT_EQ(s.source_path, (kScenarioDir / "paper-sim.pbtxt").string());
  EXPECT_DOUBLE_EQ(s.step_s, 0.01);
  EXPECT_DOUBLE_EQ(s.duration_s, 60.0);
  EXPECT_EQ(s.StepCount(), 6000);
  EXPECT_EQ(s.world.substeps, 10);
  ExpectPaperLissajous(s.leader_trajectory);

  ASSERT_EQ(s.robots.size(), 2u);
  const RobotConfig& leader = s.Robot(1);
  const RobotConfig& follower = s.Robot(2);
  EXPECT_EQ(s.RootId(), 1);
  EXPECT_FALSE(leader.leader_id.has_value());
  EXPECT_EQ(follower.leader_id, 1);
  ExpectVec3Eq(leader.initial_pose, Vec3(0.6, 0.4, 0.0));
  ExpectVec3Eq(follower.initial_pose, Vec3(0.85, 0.032, 0.0));
  ExpectPaperRobotModel(leader.model);
  ExpectPaperRobotModel(follower.model);
  ExpectPaperFormation(follower.formation);
  ExpectPaperDisturbances(leader, follower);

  EXPECT_EQ(s.controller.kind, control::ControllerKind::kAdrc);
  ExpectPaperAdrcGains(s.controller);
  ExpectPaperObservers(s.controller);
  EXPECT_EQ(s.plant.mode, PlantConfig::Mode::kLockstep);
  EXPECT_DOUBLE_EQ(s.sensor.position_noise_stddev_m, 0.0);
  EXPECT_TRUE(s.world.platforms.empty());
  EXPECT_TRUE(s.faults.empty());
}

TEST(ScenarioFiles, PaperSimParamsMatchTheControlLibrarysPaperParams) {
  const Scenario s = Load("paper-sim.pbtxt");
  const control::ControllerParams leader = LeaderParams(s, s.Robot(1));
  const control::ControllerParams follower = FollowerParams(s, s.Robot(2));
  const control::ControllerParams paper_leader =
      control::PaperLeaderParams(s.Robot(1).model, control::ControllerKind::kAdrc, s.step_s);
  const control::ControllerParams paper_follower =
      control::PaperFollowerParams(s.Robot(2).model, control::ControllerKind::kAdrc, s.step_s);
  ExpectVec3Eq(leader.adrc.kp, paper_leader.adrc.kp);
  ExpectVec3Eq(leader.adrc.kd, paper_leader.adrc.kd);
  ExpectVec3Eq(follower.adrc.kp, paper_follower.adrc.kp);
  ExpectVec3Eq(follower.adrc.kd, paper_follower.adrc.kd);
  EXPECT_DOUBLE_EQ(leader.observer.dt_s, 0.01);
  EXPECT_DOUBLE_EQ(follower.observer.dt_s, 0.01);
  EXPECT_EQ(leader.observer.angular_axis, paper_leader.observer.angular_axis);
  EXPECT_EQ(follower.observer.angular_axis, paper_follower.observer.angular_axis);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_TRUE(leader.observer.phi[axis].isApprox(paper_leader.observer.phi[axis], 1e-12));
    EXPECT_TRUE(follower.observer.phi[axis].isApprox(paper_follower.observer.phi[axis], 1e-12));
    EXPECT_TRUE(
        follower.observer.gamma_e[axis].isApprox(paper_follower.observer.gamma_e[axis], 1e-12));
  }
  EXPECT_DOUBLE_EQ(follower.robot.params().torque_limit_nm, 1.4);
}

TEST(ScenarioFiles, PaperSimSlidingModeIsTheSameScenarioWithSuperTwisting) {
  const Scenario adrc = Load("paper-sim.pbtxt");
  const Scenario sm = Load("paper-sim-sm.pbtxt");
  EXPECT_EQ(sm.controller.kind, control::ControllerKind::kSlidingMode);
  for (const control::SlidingModeGains& g :
       {sm.controller.leader_sliding_mode, sm.controller.follower_sliding_mode}) {
    ExpectVec3Eq(g.k, Vec3::Constant(30));
    ExpectVec3Eq(g.k_bar, Vec3::Constant(0.01));
    ExpectVec3Eq(g.beta, Vec3::Constant(6));
  }
  ExpectPaperObservers(sm.controller);
  EXPECT_DOUBLE_EQ(sm.step_s, adrc.step_s);
  EXPECT_DOUBLE_EQ(sm.duration_s, adrc.duration_s);
  ExpectPaperLissajous(sm.leader_trajectory);
  ASSERT_EQ(sm.robots.size(), 2u);
  for (int id : {1, 2}) {
    ExpectVec3Eq(sm.Robot(id).initial_pose, adrc.Robot(id).initial_pose);
    EXPECT_EQ(sm.Robot(id).leader_id, adrc.Robot(id).leader_id);
    ExpectPaperRobotModel(sm.Robot(id).model);
  }
  ExpectPaperDisturbances(sm.Robot(1), sm.Robot(2));
  EXPECT_EQ(LeaderParams(sm, sm.Robot(1)).kind, control::ControllerKind::kSlidingMode);
}

TEST(ScenarioFiles, Convoy10IsAChainStartingInFormation) {
  const Scenario s = Load("convoy-10.pbtxt");
  ASSERT_EQ(s.robots.size(), 10u);
  EXPECT_DOUBLE_EQ(s.duration_s, 60.0);
  EXPECT_EQ(s.RootId(), 1);
  EXPECT_EQ(s.TopologicalOrder(), (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  ExpectPaperLissajous(s.leader_trajectory);
  // No controller block: the loader's defaults are the paper's gains.
  EXPECT_EQ(s.controller.kind, control::ControllerKind::kAdrc);
  ExpectPaperAdrcGains(s.controller);
  ExpectPaperObservers(s.controller);
  // The root starts on its reference.
  ExpectVec3Eq(s.Robot(1).initial_pose, control::Evaluate(s.leader_trajectory, 0.0).q);
  for (int id = 2; id <= 10; ++id) {
    SCOPED_TRACE(id);
    const RobotConfig& robot = s.Robot(id);
    ASSERT_EQ(robot.leader_id, id - 1);
    EXPECT_EQ(s.FollowersOf(id - 1), std::vector<int>{id});
    ExpectPaperRobotModel(robot.model);
    ExpectPaperFormation(robot.formation);
    // Starts within 1 mm and 1 mrad of its formation reference (poses rounded to 0.1 mm).
    const Vec3 eta =
        control::FormationCoordinates(s.Robot(id - 1).initial_pose, robot.initial_pose);
    ExpectVec3Eq(eta, Vec3(0.4, kPi / 4, 0.0), 1e-3);
  }
  // The disturbance is the Bullet plant's ground friction (a robot without torque stops), no psi.
  for (const RobotConfig& robot : s.robots) {
    ExpectVec3Eq(robot.disturbance.Evaluate(3.0), Vec3::Zero());
  }
  EXPECT_DOUBLE_EQ(s.world.coulomb_friction_n, 1.0);
  EXPECT_DOUBLE_EQ(s.world.viscous_friction_n_s_per_m, 0.5);
}

TEST(ScenarioFiles, Convoy32AndTheLossScenario) {
  const Scenario c32 = Load("convoy-32.pbtxt");
  ASSERT_EQ(c32.robots.size(), 32u);
  for (int id = 2; id <= 32; ++id) {
    const Vec3 eta =
        control::FormationCoordinates(c32.Robot(id - 1).initial_pose, c32.Robot(id).initial_pose);
    ExpectVec3Eq(eta, Vec3(0.5, kPi / 4, 0.0), 1e-3);
  }
  const Scenario loss = Load("convoy-10-loss.pbtxt");
  ASSERT_EQ(loss.faults.size(), 2u);
  EXPECT_EQ(loss.faults[0].kind, Fault::Kind::kKill);
  EXPECT_EQ(loss.faults[0].robot_id, 5);
  EXPECT_DOUBLE_EQ(loss.faults[0].at_s, 20.0);
  EXPECT_EQ(loss.faults[1].kind, Fault::Kind::kRestart);
  EXPECT_DOUBLE_EQ(loss.faults[1].at_s, 40.0);
}

// The distributed scenarios: convoy-10's chain with one host per robot and a base station, in
// real time, and the faults their names say.
TEST(ScenarioFiles, DistributedScenariosPlaceEveryRobotOnItsOwnHost) {
  const Scenario c10 = Load("convoy-10.pbtxt");
  for (const char* file :
       {"distributed-10.pbtxt", "distributed-10-partition.pbtxt", "distributed-10-loss.pbtxt"}) {
    SCOPED_TRACE(file);
    const Scenario s = Load(file);
    ASSERT_EQ(s.robots.size(), 10u);
    ASSERT_EQ(s.hosts.size(), 11u);
    EXPECT_EQ(s.plant.mode, PlantConfig::Mode::kRealTime);
    EXPECT_DOUBLE_EQ(s.duration_s, 60.0);
    ASSERT_NE(s.BaseStation(), nullptr);
    EXPECT_TRUE(s.BaseStation()->robot_ids.empty());
    for (const RobotConfig& robot : s.robots) {
      const HostConfig* host = s.HostOfRobot(robot.id);
      ASSERT_NE(host, nullptr);
      EXPECT_EQ(host->name, "r" + std::to_string(robot.id));
      EXPECT_EQ(host->robot_ids.size(), 1u);
      ExpectVec3Eq(robot.initial_pose, c10.Robot(robot.id).initial_pose, 0.0);
    }
  }
  EXPECT_TRUE(Load("distributed-10.pbtxt").faults.empty());
  const Scenario partition = Load("distributed-10-partition.pbtxt");
  ASSERT_EQ(partition.faults.size(), 1u);
  EXPECT_EQ(partition.faults[0].kind, Fault::Kind::kPartition);
  EXPECT_EQ(partition.faults[0].hosts, std::vector<std::string>{"r5"});
  EXPECT_DOUBLE_EQ(partition.faults[0].at_s, 20.0);
  EXPECT_DOUBLE_EQ(partition.faults[0].duration_s, 5.0);
  EXPECT_TRUE(partition.HasNetworkFaults());
  const Scenario loss = Load("distributed-10-loss.pbtxt");
  ASSERT_EQ(loss.faults.size(), 1u);
  EXPECT_EQ(loss.faults[0].kind, Fault::Kind::kPacketLoss);
  EXPECT_TRUE(loss.faults[0].hosts.empty()) << "every host";
  EXPECT_DOUBLE_EQ(loss.faults[0].loss_percent, 10.0);
  EXPECT_DOUBLE_EQ(loss.faults[0].duration_s, 0.0) << "to the end";
}

TEST(ScenarioFiles, Section52Experiments) {
  const Scenario exp1 = Load("exp1-circle.pbtxt");
  EXPECT_DOUBLE_EQ(exp1.step_s, 0.005);  // 200 Hz motion capture
  EXPECT_DOUBLE_EQ(exp1.sensor.position_noise_stddev_m, 0.0005);
  ASSERT_TRUE(std::holds_alternative<control::Circle>(exp1.leader_trajectory));
  EXPECT_DOUBLE_EQ(std::get<control::Circle>(exp1.leader_trajectory).radius_m, 0.5);
  ExpectVec3Eq(exp1.Robot(1).initial_pose, Vec3(0.8794, 0.0253, 0.2061));
  ExpectVec3Eq(exp1.Robot(2).initial_pose, Vec3(0.6232, 0.6837, 0.0673));
  EXPECT_TRUE(exp1.world.platforms.empty());
  const Scenario exp2 = Load("exp2-incline.pbtxt");
  ASSERT_EQ(exp2.world.platforms.size(), 1u);
  EXPECT_NEAR(exp2.world.platforms[0].tilt_rad, 10.0 * kPi / 180.0, 1e-15);
}

}  // namespace
}  // namespace convoy::scenario
