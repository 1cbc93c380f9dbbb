// Robot config files (RobotFile, robot_file.hpp): the shipped examples load with what they
// say; every kind of bad input is rejected at load with the file, the 1-based line:column of
// the offending field ('@' in each case's text) and its path; and a scenario's robot seen as a
// robot file (RobotFileFor, what every agent of a launch works from) keeps the scenario's
// step, model, controller, DDS and timing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "convoy/scenario/robot_file.hpp"
#include "rejection_table.hpp"

namespace convoy::scenario {
namespace {

using ::testing::HasSubstr;
const std::filesystem::path kRobotsDir = CONVOY_ROBOTS_DIR;
const std::filesystem::path kScenariosDir = CONVOY_SCENARIO_DIR;

TEST(RobotFile, TheShippedPwmRobotLoadsWithWhatItSays) {
  const RobotFile robot = LoadRobotFile(kRobotsDir / "robot.pbtxt");
  EXPECT_EQ(robot.id, 1);
  EXPECT_DOUBLE_EQ(robot.step_s, 0.01);
  EXPECT_TRUE(robot.real_time);
  EXPECT_FALSE(robot.duration_s.has_value());
  EXPECT_EQ(robot.MaxTick(), std::numeric_limits<std::uint64_t>::max());
  EXPECT_DOUBLE_EQ(robot.model.mass_kg, 1.82);
  EXPECT_DOUBLE_EQ(robot.model.torque_limit_nm, 1.4);
  EXPECT_EQ(robot.controller.kind, control::ControllerKind::kAdrc);
  EXPECT_EQ(robot.dds.discovery, DdsConfig::Discovery::kServer);
  EXPECT_EQ(robot.dds.discovery_server, "192.168.1.10:11811");
  EXPECT_EQ(robot.pose_source, "convoy-mocap");
  EXPECT_TRUE(robot.security.keystore.empty());
  ASSERT_TRUE(robot.driver.has_value());
  EXPECT_EQ(robot.driver->protocol, MotorDriverConfig::Protocol::kPwmFrames);
  EXPECT_EQ(robot.driver->devices, std::vector<std::string>{"/dev/rfcomm0"});
  EXPECT_EQ(robot.driver->baud, 115200);
  EXPECT_DOUBLE_EQ(robot.driver->gain_pwm_per_nm, 72.7802);
  EXPECT_DOUBLE_EQ(robot.driver->dead_zone_pwm, 10.917);
  EXPECT_EQ(robot.driver->max_pwm, 255);
  EXPECT_DOUBLE_EQ(robot.driver->torque_timeout_ms, 100.0);
}

TEST(RobotFile, TheShippedOdriveRobotHasTwoBoardsAndThePapersDefaults) {
  const RobotFile robot = LoadRobotFile(kRobotsDir / "robot-odrive.pbtxt");
  EXPECT_EQ(robot.id, 2);
  ASSERT_TRUE(robot.driver.has_value());
  EXPECT_EQ(robot.driver->protocol, MotorDriverConfig::Protocol::kOdriveAscii);
  EXPECT_EQ(robot.driver->devices, (std::vector<std::string>{"/dev/ttyACM0", "/dev/ttyACM1"}));
  const control::OmniParams paper;
  EXPECT_EQ(robot.model.mass_kg, paper.mass_kg);
  EXPECT_EQ(robot.model.body_inertia_kgm2, paper.body_inertia_kgm2);
  EXPECT_EQ(robot.controller.leader_adrc.kp, control::PaperLeaderAdrc().kp);
}

TEST(RobotFile, AMinimalFileIsAPapersRobotOnThePlantsPoses) {
  const RobotFile robot = ParseRobotFile("id: 7\n", "min.pbtxt");
  EXPECT_EQ(robot.id, 7);
  EXPECT_EQ(robot.pose_source, kPlantPoseSource);
  EXPECT_FALSE(robot.driver.has_value());
  EXPECT_EQ(robot.dds.domain_id, 0);
  EXPECT_EQ(robot.source_path, "min.pbtxt");
  const RobotFile timed =
      ParseRobotFile("id: 7 step_s: 0.02 duration_s: 3 timing: LOCKSTEP\n", "t");
  EXPECT_FALSE(timed.real_time);
  EXPECT_EQ(timed.MaxTick(), 150u);
}

TEST(RobotFile, AScenariosRobotKeepsTheScenariosSettings) {
  const Scenario scenario = LoadScenario(kScenariosDir / "paper-sim.pbtxt");
  const RobotFile robot = RobotFileFor(scenario, 2);
  EXPECT_EQ(robot.id, 2);
  EXPECT_EQ(robot.step_s, scenario.step_s);
  EXPECT_EQ(robot.model.mass_kg, scenario.Robot(2).model.mass_kg);
  EXPECT_EQ(robot.controller.follower_adrc.kd, scenario.controller.follower_adrc.kd);
  EXPECT_EQ(robot.dds.domain_id, scenario.dds.domain_id);
  EXPECT_EQ(robot.real_time, scenario.plant.mode == PlantConfig::Mode::kRealTime);
  EXPECT_EQ(robot.MaxTick(), static_cast<std::uint64_t>(scenario.StepCount()));
  EXPECT_EQ(robot.pose_source, kPlantPoseSource);
  EXPECT_THROW(RobotFileFor(scenario, 9), std::out_of_range);
}

TEST(RobotFile, AFileThatIsNotThereNamesItself) {
  try {
    LoadRobotFile("/nonexistent/robot.pbtxt");
    FAIL() << "loaded";
  } catch (const ScenarioError& error) {
    EXPECT_THAT(error.what(),
                HasSubstr("/nonexistent/robot.pbtxt: expected a robot config file, got no such "
                          "file"));
  }
}

using test_support::RejectionCase;

std::vector<RejectionCase> Rejections() {
  const std::string pwm = "driver { protocol: PWM_FRAMES device: \"/dev/ttyUSB0\" ";
  return {
      {"NoId", "@step_s: 0.01\n", "id", "expected a robot id > 0, got 0"},
      {"NegativeId", "@id: -3\n", "id", "expected a robot id > 0, got -3"},
      {"UnknownField", "id: 1\n@wheels: 3\n", "", "has no field named \"wheels\""},
      {"StepTooSmall", "id: 1\n@step_s: 1e-6\n", "step_s", "expected a control step in"},
      {"DurationNotWholeSteps", "id: 1\n@duration_s: 0.015\n", "duration_s",
       "expected a whole number of steps"},
      {"NegativeMass", "id: 1\nmodel { @mass_kg: -1 }\n", "model.mass_kg", "expected a mass"},
      {"NanGain", "id: 1\ncontroller { leader_adrc { kp { @x: nan y: 1 theta: 1 } } }\n",
       "controller.leader_adrc.kp.x", "finite"},
      {"BadDomain", "id: 1\ndds { @domain_id: 400 }\n", "dds.domain_id",
       "expected a DDS domain id"},
      {"EmptyKeystore", "id: 1\n@security { }\n", "security.keystore",
       "expected a keystore directory"},
      {"PwmWithoutDevice", "id: 1\n@driver { protocol: PWM_FRAMES }\n", "driver.device",
       "expected one serial device (PWM_FRAMES), got 0"},
      {"OdriveWithOneDevice",
       "id: 1\ndriver { protocol: ODRIVE_ASCII @device: \"/dev/ttyACM0\" }\n", "driver.device[0]",
       "expected two serial devices"},
      {"RelativeDevice", "id: 1\ndriver { @device: \"ttyUSB0\" }\n", "driver.device[0]",
       "expected an absolute device path"},
      {"OddBaud", "id: 1\n" + pwm + "@baud: 12345 }\n", "driver.baud", "expected a standard rate"},
      {"PwmTooWide", "id: 1\n" + pwm + "pwm { @max_pwm: 40000 } }\n", "driver.pwm.max_pwm",
       "expected 1..32767, got 40000"},
      {"NegativePwmGain", "id: 1\n" + pwm + "pwm { @gain_pwm_per_nm: -72 } }\n",
       "driver.pwm.gain_pwm_per_nm", "expected a PWM per N m"},
      {"DeadZonePastTheRange", "id: 1\n" + pwm + "pwm { @dead_zone_pwm: 300 } }\n",
       "driver.pwm.dead_zone_pwm", "expected less than max_pwm = 255"},
      {"PwmBlockForOdrive",
       "id: 1\ndriver { protocol: ODRIVE_ASCII device: \"/dev/a\" device: \"/dev/b\" @pwm { } }\n",
       "driver.pwm", "expected no pwm block with ODRIVE_ASCII"},
      {"ZeroTimeout", "id: 1\n" + pwm + "@torque_timeout_ms: 0 }\n", "driver.torque_timeout_ms",
       "expected a timeout (ms)"},
  };
}

class RobotFileRejection : public ::testing::TestWithParam<RejectionCase> {};

TEST_P(RobotFileRejection, NamesFileLineColumnAndField) {
  test_support::ExpectRejected(GetParam(), [](const std::string& text, const std::string& source) {
    ParseRobotFile(text, source);
  });
}

INSTANTIATE_TEST_SUITE_P(Table, RobotFileRejection, ::testing::ValuesIn(Rejections()),
                         [](const ::testing::TestParamInfo<RejectionCase>& info) {
                           return info.param.name;
                         });

}  // namespace
}  // namespace convoy::scenario
