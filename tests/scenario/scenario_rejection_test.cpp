// Every kind of bad scenario input is rejected at load, with the file name, the 1-based
// line:column of the offending field and its path. In each case's text, '@' marks the position
// the error must point at (it is removed before parsing).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "convoy/scenario/scenario.hpp"
#include "rejection_table.hpp"

namespace convoy::scenario {
namespace {

using ::testing::HasSubstr;

using test_support::RejectionCase;

const std::string kTrajectory = "leader_trajectory { lissajous {} }\n";
const std::string kTwoRobots =
    "robot { id: 1 initial_pose { x_m: 1 } }\n"
    "robot { id: 2 leader_id: 1 initial_pose { x_m: 0.6 } }\n";

// Two hosts: a base station with robot 1's agent, and robot 2's computer.
const std::string kHosts =
    "host { name: \"base\" base_station: true robot: 1 }\n"
    "host { name: \"r2\" robot: 2 }\n";

// A valid scenario plus `extra` at the end.
std::string Valid(const std::string& extra) {
  return "duration_s: 1\n" + kTrajectory + kTwoRobots + extra;
}
// A valid scenario whose robots are `robots`.
std::string WithRobots(const std::string& robots) {
  return "duration_s: 1\n" + kTrajectory + robots;
}
// A valid scenario whose leader trajectory is `trajectory`.
std::string WithTrajectory(const std::string& trajectory) {
  return "duration_s: 1\n" + trajectory + kTwoRobots;
}
// The follower (robot 2) carries `block`.
std::string FollowerWith(const std::string& block) {
  return WithRobots(
      "robot { id: 1 initial_pose { x_m: 1 } }\n"
      "robot { id: 2 leader_id: 1 initial_pose { x_m: 0.6 }\n  " +
      block + "\n}\n");
}

// `count` robots in a chain, 1 m apart; '@' marks robot[marked].
std::string ChainOf(int count, int marked) {
  std::string robots;
  for (int i = 0; i < count; ++i) {
    robots += i == marked ? "@robot" : "robot";
    robots += " { id: " + std::to_string(i + 1) +
              (i > 0 ? " leader_id: " + std::to_string(i) : std::string()) +
              " initial_pose { x_m: " + std::to_string(i) + " } }\n";
  }
  return robots;
}

// `count` waypoints a second apart; '@' marks point[marked].
std::string WaypointsOf(int count, int marked) {
  std::string points = "leader_trajectory { waypoints {\n";
  for (int i = 0; i < count; ++i) {
    points += std::string(i == marked ? "@point" : "point") + " { t_s: " + std::to_string(i) +
              " x_m: " + std::to_string(i) + " }\n";
  }
  return points + "} }\n";
}

std::vector<RejectionCase> Cases() {
  return {
      // Syntax and schema errors, reported by the text parser.
      {"SyntaxError", Valid("robot { id: 3 initial_pose { x_m: @} }\n"), "", "Expected double"},
      {"UnknownField", Valid("robot_defaults { model { @mas_kg: 1 } }\n"), "",
       "no field named \"mas_kg\""},
      {"UnknownEnumValue", Valid("controller { type: @PID }\n"), "", "PID"},
      {"TwoTrajectories", WithTrajectory("leader_trajectory { lissajous {} @circle {} }\n"), "",
       "oneof"},
      {"FieldTwice", "duration_s: 1\n@duration_s: 2\n" + kTrajectory + kTwoRobots, "",
       "specified multiple times"},

      // Step, duration, substeps.
      {"StepZero", "@step_s: 0\n" + Valid(""), "step_s", "expected a control step > 0, got 0"},
      {"StepNegative", "@step_s: -0.01\n" + Valid(""), "step_s", "got -0.01"},
      {"StepNan", "@step_s: nan\n" + Valid(""), "step_s", "expected a finite number, got nan"},
      {"StepInf", "@step_s: inf\n" + Valid(""), "step_s", "expected a finite number, got inf"},
      {"NameNotUtf8", "@name: \"convoy-\\xff\"\n" + Valid(""), "name",
       "expected valid UTF-8, got other bytes"},
      {"NameOverlongUtf8", "@name: \"\\xc0\\xaf\"\n" + Valid(""), "name",
       "expected valid UTF-8, got other bytes"},
      {"NameSurrogateUtf8", "@name: \"\\xed\\xa0\\x80\"\n" + Valid(""), "name",
       "expected valid UTF-8, got other bytes"},
      {"StepDenormal", "@step_s: 1e-320\n" + Valid(""), "step_s",
       "expected a control step in [0.0001, 1] s, got"},
      {"StepAboveOneSecond", "@step_s: 2\n" + Valid(""), "step_s",
       "expected a control step in [0.0001, 1] s, got 2 s"},
      {"DurationUnderOneStep", "step_s: 0.01\n@duration_s: 1e-9\n" + kTrajectory + kTwoRobots,
       "duration_s", "expected 1 to 10000000 steps of step_s = 0.01 s, got 0"},
      {"DurationTooManySteps", "step_s: 0.0001\n@duration_s: 10000\n" + kTrajectory + kTwoRobots,
       "duration_s", "expected 1 to 10000000 steps of step_s = 0.0001 s, got 100000000"},
      {"DurationMissing", "@" + kTrajectory + kTwoRobots, "duration_s",
       "expected a duration > 0 s, got none"},
      {"DurationZero", "@duration_s: 0\n" + kTrajectory + kTwoRobots, "duration_s",
       "expected a duration > 0, got 0"},
      {"DurationNegative", "@duration_s: -5\n" + kTrajectory + kTwoRobots, "duration_s", "got -5"},
      {"DurationNotWholeSteps", "step_s: 0.01\n@duration_s: 1.005\n" + kTrajectory + kTwoRobots,
       "duration_s", "expected a whole number of steps of step_s = 0.01 s, got 1.005 s"},
      {"PlantSubstepsZero", "@plant_substeps: 0\n" + Valid(""), "plant_substeps",
       "expected 1 to 100000 substeps per step, got 0"},
      {"PlantSubstepsTooMany", Valid("@plant_substeps: 100001\n"), "plant_substeps",
       "expected 1 to 100000 substeps per step, got 100001"},

      // Robot model (own block and robot_defaults).
      {"MassNegative", FollowerWith("model { @mass_kg: -1 }"), "robot[1].model.mass_kg",
       "expected a mass (kg) > 0, got -1"},
      {"MassZero", FollowerWith("model { @mass_kg: 0 }"), "robot[1].model.mass_kg",
       "expected a mass (kg) > 0, got 0"},
      {"MassNan", FollowerWith("model { @mass_kg: nan }"), "robot[1].model.mass_kg",
       "expected a finite number, got nan"},
      {"MassInf", FollowerWith("model { @mass_kg: inf }"), "robot[1].model.mass_kg",
       "expected a finite number, got inf"},
      {"DefaultMassNegative", Valid("robot_defaults { model { @mass_kg: -2 } }\n"),
       "robot_defaults.model.mass_kg", "expected a mass (kg) > 0, got -2"},
      {"WheelRadiusZero", FollowerWith("model { @wheel_radius_m: 0 }"),
       "robot[1].model.wheel_radius_m", "expected a wheel radius (m) > 0, got 0"},
      {"CenterToWheelNegative", FollowerWith("model { @center_to_wheel_m: -0.1 }"),
       "robot[1].model.center_to_wheel_m", "got -0.1"},
      {"WheelInertiaNegative", FollowerWith("model { @wheel_inertia_kgm2: -1e-5 }"),
       "robot[1].model.wheel_inertia_kgm2", "expected an inertia (kg m^2) > 0"},
      {"BodyInertiaZero", FollowerWith("model { @body_inertia_kgm2: 0 }"),
       "robot[1].model.body_inertia_kgm2", "expected an inertia (kg m^2) > 0, got 0"},
      {"BodyInertiaNan", FollowerWith("model { @body_inertia_kgm2: -nan }"),
       "robot[1].model.body_inertia_kgm2", "expected a finite number"},
      {"TorqueLimitZero", FollowerWith("model { @torque_limit_nm: 0 }"),
       "robot[1].model.torque_limit_nm", "expected a torque limit (N m) > 0, got 0"},
      {"TorqueLimitNegative", FollowerWith("model { @torque_limit_nm: -1.4 }"),
       "robot[1].model.torque_limit_nm", "got -1.4"},
      {"WheelOffsetOutOfRange", FollowerWith("model { @wheel_offset_rad: 2 }"),
       "robot[1].model.wheel_offset_rad",
       "expected pi/6 = 0.5235987755982988 rad (wheels 120 degrees apart), got 2"},

      // Robot ids and topology.
      {"NoRobots", "@duration_s: 1\n" + kTrajectory, "robot",
       "expected at least one robot, got none"},
      {"IdZero", WithRobots("robot { @id: 0 initial_pose {} }\n"), "robot[0].id",
       "expected a robot id > 0, got 0"},
      {"IdMissing", WithRobots("@robot { initial_pose {} }\n"), "robot[0].id",
       "expected a robot id > 0, got 0"},
      {"IdNegative", WithRobots("robot { @id: -3 initial_pose {} }\n"), "robot[0].id", "got -3"},
      {"DuplicateId",
       WithRobots("robot { id: 1 initial_pose {} }\nrobot { @id: 1 initial_pose {} }\n"),
       "robot[1].id", "expected a unique robot id, got 1, already used by robot[0]"},
      {"UnknownLeader",
       WithRobots("robot { id: 1 initial_pose {} }\n"
                  "robot { id: 2 @leader_id: 7 initial_pose { x_m: 1 } }\n"),
       "robot[1].leader_id", "expected the id of a robot in this scenario, got 7"},
      {"NegativeLeader",
       WithRobots("robot { id: 1 initial_pose {} }\n"
                  "robot { id: 2 @leader_id: -1 initial_pose { x_m: 1 } }\n"),
       "robot[1].leader_id", "got -1"},
      {"LeadsItself",
       WithRobots("robot { id: 1 initial_pose {} }\n"
                  "robot { id: 2 @leader_id: 2 initial_pose { x_m: 1 } }\n"),
       "robot[1].leader_id", "expected another robot's id, got its own id 2"},
      {"Cycle",
       WithRobots("robot { id: 1 initial_pose {} }\n"
                  "robot { id: 2 @leader_id: 3 initial_pose { x_m: 1 } }\n"
                  "robot { id: 3 leader_id: 2 initial_pose { x_m: 2 } }\n"),
       "robot[1].leader_id", "got a cycle 2 -> 3 -> 2"},
      {"NoRoot",
       WithRobots("@robot { id: 1 leader_id: 2 initial_pose {} }\n"
                  "robot { id: 2 leader_id: 1 initial_pose { x_m: 1 } }\n"),
       "robot[0]", "expected exactly one root robot (without leader_id), got none"},
      {"TwoRoots",
       WithRobots("robot { id: 1 initial_pose {} }\n"
                  "@robot { id: 5 initial_pose { x_m: 1 } }\n"),
       "robot[1]", "got 2: robots 1 and 5 have no leader"},
      {"InitialPoseMissing", WithRobots("@robot { id: 1 }\n"), "robot[0].initial_pose",
       "expected an initial pose {x_m y_m theta_rad}, got none"},
      {"FollowerOnItsLeader",
       WithRobots("robot { id: 1 initial_pose { x_m: 1 } }\n"
                  "robot { id: 2 leader_id: 1 @initial_pose { x_m: 1 theta_rad: 1 } }\n"),
       "robot[1].initial_pose", "from its leader (robot 1), got 0 m"},
      {"RobotsOverlap",
       WithRobots("robot { id: 1 initial_pose {} }\n"
                  "robot { id: 2 leader_id: 1 initial_pose { x_m: 1 } }\n"
                  "robot { id: 3 leader_id: 2 @initial_pose { x_m: 0.1 y_m: 0.1 } }\n"),
       "robot[2].initial_pose", "expected at least 2 plant.robot_radius_m = 0.3 m from robot 1"},
      {"RobotsOverlapWithLargerRadius",
       WithRobots("robot { id: 1 initial_pose { x_m: 1 } }\n"
                  "robot { id: 2 leader_id: 1 @initial_pose { x_m: 0.6 } }\n"
                  "plant { robot_radius_m: 0.25 }\n"),
       "robot[1].initial_pose", "= 0.5 m from robot 1 (no overlap), got 0.4 m"},
      {"RobotOnObstacle",
       "duration_s: 1\n" + kTrajectory +
           "robot { id: 1 @initial_pose { x_m: 1 } }\n"
           "obstacle { x_m: 1.2 radius_m: 0.1 }\n",
       "robot[0].initial_pose", "from obstacle[0] (no overlap), got 0.2 m"},
      {"InitialPoseNan",
       WithRobots("robot { id: 1 initial_pose {} }\n"
                  "robot { id: 2 leader_id: 1 initial_pose { x_m: 1 @y_m: nan } }\n"),
       "robot[1].initial_pose.y_m", "expected a finite number, got nan"},

      // Formation reference.
      {"FormationDistanceZero", FollowerWith("formation { @d_m: 0 }"), "robot[1].formation.d_m",
       "expected d_m > |d_oscillation.amplitude|"},
      {"FormationAmplitudeTooLarge",
       FollowerWith("formation { d_m: 0.4 d_oscillation { @amplitude: -0.5 omega_rad_s: 1 } }"),
       "robot[1].formation.d_oscillation.amplitude", "got d_m = 0.4 m and amplitude -0.5 m"},
      {"DefaultFormationDistanceNegative", Valid("robot_defaults { formation { @d_m: -0.4 } }\n"),
       "robot_defaults.formation.d_m", "expected d_m > |d_oscillation.amplitude|"},
      {"FormationNan", FollowerWith("formation { @alpha_rad: nan }"),
       "robot[1].formation.alpha_rad", "expected a finite number"},

      // Disturbance.
      {"DisturbanceEndBeforeStart", FollowerWith("disturbance { start_s: 5 @end_s: 5 }"),
       "robot[1].disturbance.end_s", "expected an end time > start_s = 5 s, got 5 s"},
      {"DisturbanceStartNegative", FollowerWith("disturbance { @start_s: -1 }"),
       "robot[1].disturbance.start_s", "expected a start time >= 0, got -1"},
      {"DisturbanceTermNan",
       FollowerWith("disturbance { y_mps2 { term {} term { @amplitude: inf } } }"),
       "robot[1].disturbance.y_mps2.term[1].amplitude", "expected a finite number, got inf"},

      // Leader trajectory.
      {"TrajectoryMissing", "@duration_s: 1\n" + kTwoRobots, "leader_trajectory",
       "expected one of lissajous, circle, line or waypoints, got none"},
      {"TrajectoryEmpty", "duration_s: 1\n@leader_trajectory {}\n" + kTwoRobots,
       "leader_trajectory", "got none"},
      {"CircleRadiusZero", WithTrajectory("leader_trajectory { circle { @radius_m: 0 } }\n"),
       "leader_trajectory.circle.radius_m", "expected a radius > 0 m, got 0 m"},
      {"CircleRadiusNegative", WithTrajectory("leader_trajectory { circle { @radius_m: -1 } }\n"),
       "leader_trajectory.circle.radius_m", "got -1 m"},
      {"TooManyRobots", WithRobots(ChainOf(kMaxRobots + 1, kMaxRobots)), "robot[1024]",
       "expected at most 1024 robots, got 1025"},
      {"TooManyWaypoints", WithTrajectory(WaypointsOf(kMaxWaypoints + 1, kMaxWaypoints)),
       "leader_trajectory.waypoints.point[64]",
       "expected at most 64 points (what the wire carries), got 65"},
      {"WaypointsEmpty", WithTrajectory("leader_trajectory { @waypoints {} }\n"),
       "leader_trajectory.waypoints", "expected at least one point, got none"},
      {"WaypointTimesNotIncreasing",
       WithTrajectory("leader_trajectory { waypoints {\n"
                      "  point { t_s: 0 }\n  point { t_s: 2 x_m: 1 }\n"
                      "  point { @t_s: 2 x_m: 2 }\n} }\n"),
       "leader_trajectory.waypoints.point[2].t_s",
       "expected a time > 2 s (strictly increasing), got 2 s"},
      {"LissajousNan", WithTrajectory("leader_trajectory { lissajous { @omega_x_rad_s: nan } }\n"),
       "leader_trajectory.lissajous.omega_x_rad_s", "expected a finite number"},

      // Controller gains and observer poles.
      {"AdrcGainNegative", Valid("controller { leader_adrc { kd { x: 90 @y: -90 theta: 60 } } }\n"),
       "controller.leader_adrc.kd.y", "expected a gain >= 0, got -90"},
      {"AdrcGainIncomplete", Valid("controller { follower_adrc { @kp { x: 1 y: 2 } } }\n"),
       "controller.follower_adrc.kp", "expected x, y and theta, got no theta"},
      {"SlidingModeGainNegative",
       Valid("controller { follower_sliding_mode { k_bar { x: 0 y: 0 @theta: -0.01 } } }\n"),
       "controller.follower_sliding_mode.k_bar.theta", "expected a gain >= 0, got -0.01"},
      {"ObserverPoleZero",
       Valid("controller { follower_observer { w { x: 60 y: 60 @theta: 0 } } }\n"),
       "controller.follower_observer.w.theta", "expected a pole (stable observer) > 0, got 0"},
      {"ObserverPoleNegative",
       Valid("controller { leader_observer { p { @x: -120 y: 120 theta: 120 } } }\n"),
       "controller.leader_observer.p.x", "got -120"},
      {"ObserverDampingNan",
       Valid("controller { leader_observer { z { x: 2 y: 2 @theta: nan } } }\n"),
       "controller.leader_observer.z.theta", "expected a finite number"},
      {"ControllerTypeUnknownNumber", Valid("controller { @type: 7 }\n"), "controller.type",
       "expected ADRC or SLIDING_MODE, got 7"},

      // Hardware in the loop: a scenario's driver block names no device (the launch connects
      // the driver to the plant's board), and needs the real-time plant.
      {"DriverWithADevice",
       FollowerWith("driver { @device: \"/dev/ttyUSB0\" }") + "plant { mode: REAL_TIME }\n",
       "robot[1].driver.device[0]", "expected no device in a scenario"},
      {"DefaultDriverWithADevice",
       Valid("robot_defaults { driver { @device: \"/dev/ttyUSB0\" } }\n"
             "plant { mode: REAL_TIME }\n"),
       "robot_defaults.driver.device[0]", "expected no device in a scenario"},
      {"DriverBadBaud", FollowerWith("driver { @baud: 1234 }") + "plant { mode: REAL_TIME }\n",
       "robot[1].driver.baud", "expected a standard rate"},
      {"DriverInLockstep", FollowerWith("driver { }") + "plant { @mode: LOCKSTEP }\n", "plant.mode",
       "expected REAL_TIME: robot 2 has a motor driver"},
      // Plant, world, sensor, DDS.
      {"PlantDeadlineZero", Valid("plant { @lockstep_deadline_ms: 0 }\n"),
       "plant.lockstep_deadline_ms", "expected a deadline > 0, got 0"},
      {"PlantTorqueTimeoutZero", Valid("plant { @torque_timeout_ms: 0 }\n"),
       "plant.torque_timeout_ms", "expected a torque timeout > 0, got 0"},
      {"PlantTorqueTimeoutNegative", Valid("plant {\n  @torque_timeout_ms: -5 }\n"),
       "plant.torque_timeout_ms", "expected a torque timeout > 0, got -5"},
      {"PlantFrictionNegative", Valid("plant { @viscous_friction_n_s_per_m: -0.1 }\n"),
       "plant.viscous_friction_n_s_per_m", "expected a friction coefficient >= 0, got -0.1"},
      {"PlantGravityNegative", Valid("plant { @gravity_mps2: -9.81 }\n"), "plant.gravity_mps2",
       "got -9.81"},
      {"PlantCoulombFrictionNegative", Valid("plant { @coulomb_friction_n: -1 }\n"),
       "plant.coulomb_friction_n", "expected a friction force >= 0, got -1"},
      {"PlantAngularViscousFrictionNegative",
       Valid("plant { @angular_viscous_friction_nm_s_per_rad: -0.01 }\n"),
       "plant.angular_viscous_friction_nm_s_per_rad",
       "expected a friction coefficient >= 0, got -0.01"},
      {"PlantAngularCoulombFrictionNegative",
       Valid("plant { @angular_coulomb_friction_nm: -0.5 }\n"), "plant.angular_coulomb_friction_nm",
       "expected a friction torque >= 0, got -0.5"},
      {"PlantRobotRadiusZero", Valid("plant { @robot_radius_m: 0 }\n"), "plant.robot_radius_m",
       "expected a radius > 0, got 0"},
      {"PlantRobotHeightNegative", Valid("plant { @robot_height_m: -0.1 }\n"),
       "plant.robot_height_m", "expected a height > 0, got -0.1"},
      {"PlatformXMinNotBelowXMax",
       Valid("inclined_platform { x_min_m: 1 @x_max_m: 1 y_min_m: 0 y_max_m: 1 }\n"),
       "inclined_platform[0].x_max_m", "expected x_max_m > x_min_m = 1 m, got 1 m"},
      {"PlatformYMinAboveYMax",
       Valid("inclined_platform { x_max_m: 1 y_max_m: 1 }\n"
             "inclined_platform { x_max_m: 1 y_min_m: 2 @y_max_m: 1 }\n"),
       "inclined_platform[1].y_max_m", "expected y_max_m > y_min_m = 2 m, got 1 m"},
      {"PlatformTiltTooSteep",
       Valid("inclined_platform { x_max_m: 1 y_max_m: 1 @tilt_rad: 0.7854 }\n"),
       "inclined_platform[0].tilt_rad", "expected |tilt_rad| < pi/4 (45 deg)"},
      {"PlatformTiltAtTheLimit",
       Valid("inclined_platform { x_max_m: 1 y_max_m: 1 @tilt_rad: 0.7853981633974483 }\n"),
       "inclined_platform[0].tilt_rad",
       "expected |tilt_rad| < pi/4 (45 deg), got 0.785398163397 rad (45 deg)"},
      {"PlatformTiltTooSteepOnItsOwnLine",
       Valid("inclined_platform { x_max_m: 1 y_max_m: 1 }\n"
             "inclined_platform {\n  x_min_m: -1 x_max_m: 1\n  y_max_m: 1\n"
             "  uphill_heading_rad: 3.14\n   @tilt_rad: 0.8\n}\n"),
       "inclined_platform[1].tilt_rad", "got 0.8 rad (45.8366236105 deg)"},
      {"PlatformTiltTooSteepNegative",
       Valid("inclined_platform { x_max_m: 1 y_max_m: 1 @tilt_rad: -1 }\n"),
       "inclined_platform[0].tilt_rad", "got -1 rad"},
      {"ObstacleRadiusZero", Valid("obstacle { x_m: 1 @radius_m: 0 }\n"), "obstacle[0].radius_m",
       "expected a radius > 0, got 0"},
      {"ObstacleRadiusMissing", Valid("@obstacle { x_m: 1 }\n"), "obstacle[0].radius_m",
       "expected a radius > 0, got 0"},
      {"SensorPositionNoiseNegative", Valid("sensor { @position_noise_stddev_m: -0.001 }\n"),
       "sensor.position_noise_stddev_m", "expected a standard deviation >= 0, got -0.001"},
      {"SensorAngleNoiseNegative", Valid("sensor { @angle_noise_stddev_rad: -1 }\n"),
       "sensor.angle_noise_stddev_rad", "expected a standard deviation >= 0, got -1"},
      {"SensorLatencyNegative", Valid("sensor { @latency_s: -0.1 }\n"), "sensor.latency_s",
       "expected a latency >= 0, got -0.1"},
      // Deleted, reserved fields: an unknown field, as the text parser would not say it.
      {"SensorRateRemoved", Valid("sensor {\n  latency_s: 0.01\n  @rate_hz: 200\n}\n"), "",
       "Message type \"convoy.scenario.proto.Sensor\" has no field named \"rate_hz\""},
      {"DdsDomainTooLarge", Valid("dds { @domain_id: 233 }\n"), "dds.domain_id",
       "expected a DDS domain id in 0..232, got 233"},
      {"DdsDomainNegative", Valid("dds { @domain_id: -1 }\n"), "dds.domain_id", "got -1"},
      {"DdsDiscoveryServerWithoutPort", Valid("dds { @discovery_server: \"localhost\" }\n"),
       "dds.discovery_server", "expected \"host:port\""},

      // Faults.
      {"FaultUnknownRobot", Valid("fault { at_s: 0.5 @kill_agent: 9 }\n"), "fault[0].kill_agent",
       "expected the id of a robot in this scenario, got 9"},
      {"FaultStopUnknownRobot",
       Valid("fault { at_s: 0.5 stop_agent { @robot_id: 4 duration_s: 1 } }\n"),
       "fault[0].stop_agent.robot_id", "got 4"},
      {"FaultRestartUnknownRobot",
       Valid("fault { at_s: 0.1 kill_agent: 2 }\nfault { at_s: 0.5 @restart_agent: 3 }\n"),
       "fault[1].restart_agent", "got 3"},
      {"FaultKillsRoot", Valid("fault { at_s: 0.5 @kill_agent: 1 }\n"), "fault[0].kill_agent",
       "killing the root leader (robot 1) is not supported yet"},
      {"FaultBeforeStart", Valid("fault { @at_s: -0.1 kill_agent: 2 }\n"), "fault[0].at_s",
       "expected a time in [0, duration_s = 1] s, got -0.1 s"},
      {"FaultAfterEnd", Valid("fault { @at_s: 1.5 kill_agent: 2 }\n"), "fault[0].at_s",
       "got 1.5 s"},
      {"FaultStopDurationZero",
       Valid("fault { at_s: 0.5 stop_agent { robot_id: 2 @duration_s: 0 } }\n"),
       "fault[0].stop_agent.duration_s", "expected a duration > 0, got 0"},
      {"FaultWithoutAction", Valid("@fault { at_s: 0.5 }\n"), "fault[0]",
       "expected one of kill_agent, stop_agent, restart_agent, kill_supervisor, stop_supervisor, "
       "partition, packet_loss or host_down, got none"},
      {"FaultKillSupervisorFalse", Valid("fault { at_s: 0.5 @kill_supervisor: false }\n"),
       "fault[0].kill_supervisor", "expected true, got false"},
      {"FaultStopSupervisorDurationZero",
       Valid("fault { at_s: 0.5 stop_supervisor { @duration_s: 0 } }\n"),
       "fault[0].stop_supervisor.duration_s", "expected a duration > 0, got 0"},

      // Hosts.
      {"HostBadName", Valid(kHosts + "host { @name: \"Robot_3\" }\n"), "host[2].name",
       "expected 1..12 of [a-z0-9-] starting with a letter, got \"Robot_3\""},
      {"HostNameTwice", Valid(kHosts + "host { @name: \"r2\" }\n"), "host[2].name",
       "expected a name no other host has, got \"r2\" twice"},
      {"HostBadAddress",
       Valid("host { name: \"base\" base_station: true @address: \"10.0.0.300\" robot: 1 robot: 2 "
             "}\n"),
       "host[0].address", "expected an IPv4 address (a.b.c.d), got \"10.0.0.300\""},
      {"HostUnknownRobot", Valid(kHosts + "host { name: \"r3\" @robot: 3 }\n"), "host[2].robot[0]",
       "expected the id of a robot in this scenario, got 3"},
      {"HostRobotTwice", Valid(kHosts + "host { name: \"r3\" @robot: 2 }\n"), "host[2].robot[0]",
       "expected each robot on one host, got robot 2 on \"r2\" and \"r3\""},
      {"HostNoBaseStation", "@" + Valid("host { name: \"r1\" robot: 1 robot: 2 }\n"), "host",
       "expected exactly one host with base_station: true"},
      {"HostRobotUnplaced", "@" + Valid("host { name: \"base\" base_station: true robot: 1 }\n"),
       "host", "expected every robot placed on a host, got robot 2 on none"},

      // Network faults.
      {"PartitionWithoutHosts",
       Valid("fault { at_s: 0.5 @partition { host: \"r2\" duration_s: 1 } }\n"),
       "fault[0].partition", "a network fault needs hosts"},
      {"PartitionUnknownHost",
       Valid(kHosts + "fault { at_s: 0.5 partition { @host: \"r9\" duration_s: 1 } }\n"),
       "fault[0].partition.host[0]", "expected the name of a host in this scenario, got \"r9\""},
      {"PartitionOfEveryHost",
       Valid(kHosts +
             "fault { at_s: 0.5 @partition { host: \"r2\" host: \"base\" duration_s: 1 } }\n"),
       "fault[0].partition.host", "expected a proper subset of the hosts"},
      {"PartitionDurationZero",
       Valid(kHosts + "fault { at_s: 0.5 partition { host: \"r2\" @duration_s: 0 } }\n"),
       "fault[0].partition.duration_s", "expected a duration > 0, got 0"},
      {"LossPercentAbove100", Valid(kHosts + "fault { at_s: 0.5 packet_loss { @percent: 101 } }\n"),
       "fault[0].packet_loss.percent", "expected a percentage in (0, 100], got 101"},
      {"HostDownOfBaseStation",
       Valid(kHosts + "fault { at_s: 0.5 host_down { @host: \"base\" } }\n"),
       "fault[0].host_down.host", "expected a robot host (the base station runs the plant)"},
      {"HostDownRestartBeforeDown",
       Valid(kHosts + "fault { at_s: 0.5 host_down { host: \"r2\" @restart_at_s: 0.2 } }\n"),
       "fault[0].host_down.restart_at_s",
       "expected a time in (at_s = 0.5, duration_s = 1] s, got 0.2 s"},
      {"SecurityWithoutKeystore", Valid("@security { }\n"), "security.keystore",
       "expected a keystore directory (`convoy security init DIR`), got none"},
      {"Ros2NamesOnASecuredConvoy",
       Valid("dds { @ros2_names: true }\nsecurity { keystore: \"/etc/convoy/keystore\" }\n"),
       "dds.ros2_names", "expected false with a security block"},
  };
}

class ScenarioRejection : public ::testing::TestWithParam<RejectionCase> {};

TEST_P(ScenarioRejection, NamesFileLineColumnAndField) {
  test_support::ExpectRejected(GetParam(), [](const std::string& text, const std::string& source) {
    ParseScenario(text, source);
  });
}

INSTANTIATE_TEST_SUITE_P(Table, ScenarioRejection, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<RejectionCase>& info) {
                           return info.param.name;
                         });

TEST(ScenarioRejection, TheBaseTextIsValid) {
  EXPECT_NO_THROW(ParseScenario(Valid(""), "valid.pbtxt"));
  EXPECT_NO_THROW(ParseScenario(FollowerWith("model { mass_kg: 2 }"), "valid.pbtxt"));
}

// The other side of the plant's limits the table rejects: just inside them, a scenario loads.
TEST(ScenarioRejection, ValuesJustInsideThePlantsLimitsLoad) {
  const Scenario s = ParseScenario(
      Valid("plant_substeps: 100000\n"
            "inclined_platform { x_max_m: 1 y_max_m: 1 tilt_rad: -0.785398163397448 }\n"
            "inclined_platform { x_max_m: 1 y_max_m: 1 tilt_rad: 0.785398163397448 }\n"),
      "inside.pbtxt");
  EXPECT_EQ(s.world.substeps, 100000);
  ASSERT_EQ(s.world.platforms.size(), 2u);
  EXPECT_DOUBLE_EQ(s.world.platforms[0].tilt_rad, -0.785398163397448);
  EXPECT_LT(s.world.platforms[1].tilt_rad, physics::BulletConfig::Platform::kMaxAbsTiltRad);
}

// The other side of the resource limits: the most robots and waypoints, the smallest and the
// largest step load.
TEST(ScenarioRejection, ValuesAtTheResourceLimitsLoad) {
  std::string chain = WithRobots(ChainOf(kMaxRobots, -1));
  EXPECT_EQ(ParseScenario(chain, "chain.pbtxt").robots.size(),
            static_cast<std::size_t>(kMaxRobots));
  std::string waypoints = WithTrajectory(WaypointsOf(kMaxWaypoints, -1));
  EXPECT_NO_THROW(ParseScenario(waypoints, "waypoints.pbtxt"));
  EXPECT_EQ(ParseScenario("step_s: 0.0001\n" + Valid(""), "fast.pbtxt").StepCount(), 10000);
  EXPECT_EQ(ParseScenario("step_s: 1\n" + Valid(""), "slow.pbtxt").StepCount(), 1);
  EXPECT_EQ(ParseScenario("name: \"convoy-\u00f1-\U0001F916\"\n" + Valid(""), "utf8.pbtxt").name,
            "convoy-\u00f1-\U0001F916");
}

// A file past 1 MiB is refused before it is parsed, and a device that never ends (/dev/zero)
// is read no further than that.
TEST(ScenarioRejection, AFileLargerThanTheLimitIsRefusedUnread) {
  const std::string big = Valid("") + "#" + std::string(kMaxScenarioFileBytes, 'x') + "\n";
  try {
    ParseScenario(big, "big.pbtxt");
    FAIL() << "accepted a " << big.size() << "-byte scenario";
  } catch (const ScenarioError& error) {
    EXPECT_THAT(error.what(), HasSubstr("big.pbtxt: expected a scenario of at most 1048576 bytes"));
  }
  try {
    LoadScenario("/dev/zero");
    FAIL() << "loaded /dev/zero";
  } catch (const ScenarioError& error) {
    EXPECT_THAT(error.what(), HasSubstr("/dev/zero: expected a scenario of at most 1048576 bytes"));
  }
}

TEST(ScenarioRejection, MissingFileNamesThePath) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "convoy-no-such-scenario.pbtxt";
  std::filesystem::remove(path);
  try {
    LoadScenario(path);
    FAIL() << "loaded a missing file";
  } catch (const ScenarioError& error) {
    EXPECT_THAT(error.what(), HasSubstr(path.string()));
    EXPECT_THAT(error.what(), HasSubstr("no such file"));
    EXPECT_EQ(error.line(), 0);
  }
}

// The security block's keystore is a path relative to the scenario file's folder.
TEST(ScenarioRejection, TheKeystoreIsResolvedAgainstTheScenariosFolder) {
  EXPECT_TRUE(ParseScenario(Valid(""), "/srv/convoy/plain.pbtxt").security.keystore.empty());
  EXPECT_EQ(ParseScenario(Valid("security { keystore: \"../keys/lab\" }\n"),
                          "/srv/convoy/scenarios/secure.pbtxt")
                .security.keystore,
            "/srv/convoy/keys/lab");
  EXPECT_EQ(ParseScenario(Valid("security { keystore: \"/etc/convoy/keystore\" }\n"),
                          "/srv/convoy/secure.pbtxt")
                .security.keystore,
            "/etc/convoy/keystore");
}

TEST(ScenarioRejection, DirectoryIsNotAScenario) {
  EXPECT_THROW(LoadScenario(std::filesystem::temp_directory_path()), ScenarioError);
}

TEST(ScenarioRejection, LoadedFileErrorsCarryThePath) {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / "convoy-bad-mass.pbtxt";
  {
    std::ofstream file(path);
    file << FollowerWith("model { mass_kg: -1 }");
  }
  try {
    LoadScenario(path);
    FAIL() << "loaded a bad file";
  } catch (const ScenarioError& error) {
    EXPECT_THAT(error.what(), HasSubstr(path.string() + ":5:"));
    EXPECT_THAT(error.what(),
                HasSubstr("robot[1].model.mass_kg: expected a mass (kg) > 0, got -1"));
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace convoy::scenario
