// Field overrides (convoy sim --set, convoy sweep): a path of the schema set to a value, the
// result validated by the loader as a file is; bad paths, values and refused values named.
#include "convoy/scenario/overrides.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

#include "convoy/scenario/scenario.hpp"

namespace convoy::scenario {
namespace {

const std::string kPaper = std::string(CONVOY_SCENARIO_DIR) + "/paper-sim.pbtxt";

std::string ErrorOf(const std::function<void()>& call) {
  try {
    call();
  } catch (const std::exception& error) {
    return error.what();
  }
  return "(no error)";
}

TEST(Overrides, ANumberInAnAbsentBlockAnEnumAndARepeatedBlocksElement) {
  const Scenario base = LoadScenario(kPaper);
  ASSERT_EQ(base.robots.size(), 2u);
  const Scenario changed = LoadScenarioWith(kPaper, {{"controller.type", "SLIDING_MODE"},
                                                     {"robot_defaults.formation.d_m", "0.55"},
                                                     {"robot[0].initial_pose.x_m", "-1.25"},
                                                     {"duration_s", "20"}});
  EXPECT_EQ(base.controller.kind, control::ControllerKind::kAdrc);
  EXPECT_EQ(changed.controller.kind, control::ControllerKind::kSlidingMode);
  EXPECT_DOUBLE_EQ(changed.robots[1].formation.offset[0], 0.55);
  EXPECT_DOUBLE_EQ(changed.robots[1].formation.offset[1], base.robots[1].formation.offset[1]);
  EXPECT_DOUBLE_EQ(changed.robots[0].initial_pose[0], -1.25);
  EXPECT_DOUBLE_EQ(changed.robots[0].initial_pose[1], base.robots[0].initial_pose[1]);
  EXPECT_DOUBLE_EQ(changed.duration_s, 20.0);
  EXPECT_EQ(changed.StepCount(), 2000);
  // Everything else as in the file: the leader's gains, the follower's disturbance.
  EXPECT_TRUE((changed.controller.follower_adrc.kp - base.controller.follower_adrc.kp).isZero(0.0));
  EXPECT_TRUE(
      (changed.robots[1].disturbance.Evaluate(3.0) - base.robots[1].disturbance.Evaluate(3.0))
          .isZero(0.0));
  // No overrides: the file as it is.
  EXPECT_EQ(LoadScenarioWith(kPaper, {}).duration_s, base.duration_s);
}

TEST(Overrides, AGainOfOneAxisLeavesTheOthers) {
  const Scenario base = LoadScenario(kPaper);
  const Scenario changed = LoadScenarioWith(kPaper, {{"controller.follower_adrc.kp.x", "40"}});
  EXPECT_EQ(changed.controller.follower_adrc.kp[0], 40.0);
  EXPECT_EQ(changed.controller.follower_adrc.kp[1], base.controller.follower_adrc.kp[1]);
  EXPECT_EQ(changed.controller.follower_adrc.kd[0], base.controller.follower_adrc.kd[0]);
  EXPECT_NE(base.controller.follower_adrc.kp[0], 40.0);
}

TEST(Overrides, TheValueIsTheLastOneSetAndPrintedTextRoundTripsDoubles) {
  const Scenario s =
      LoadScenarioWith(kPaper, {{"step_s", "0.02"}, {"step_s", "0.005"}, {"duration_s", "7.5"}});
  EXPECT_EQ(s.step_s, 0.005);
  const Scenario third = LoadScenarioWith(kPaper, {{"robot_defaults.formation.d_m", "0.1"}});
  EXPECT_EQ(third.robots[1].formation.offset[0], 0.1);  // exactly: 17 significant digits
}

TEST(Overrides, BadPathsAreNamedWithWhatTheyCouldBe) {
  EXPECT_NE(ErrorOf([] {
              CheckFieldPath("robot_defaults.formation.dm");
            }).find("no field 'dm' in FormationReference (its fields: d_m, alpha_rad"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              CheckFieldPath("robot.formation.d_m");
            }).find("'robot' is repeated: name one element, robot[0]"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { CheckFieldPath("controller"); }).find("is a block (Controller)"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { CheckFieldPath("step_s.x"); }).find("is a value, not a block"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { CheckFieldPath("step_s[0]"); }).find("is not repeated"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { CheckFieldPath("robot[-1].id"); }).find("an index >= 0"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { CheckFieldPath("robot_defaults..d_m"); }).find("an empty name"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { CheckFieldPath(""); }).find("expected a field path"), std::string::npos);
  EXPECT_NO_THROW(CheckFieldPath("robot[3].disturbance.x_mps2.constant"));  // the schema only
  EXPECT_NE(ErrorOf([] {
              LoadScenarioWith(kPaper, {{"robot[2].initial_pose.x_m", "1"}});
            }).find("'robot' has 2 blocks in the scenario, no [2]"),
            std::string::npos);
}

TEST(Overrides, ValuesMustBeOfTheFieldsType) {
  const auto error = [](const std::string& path, const std::string& value) {
    return ErrorOf([&] { LoadScenarioWith(kPaper, {{path, value}}); });
  };
  EXPECT_NE(error("step_s", "fast").find("field step_s: expected a finite number, got 'fast'"),
            std::string::npos);
  EXPECT_NE(error("step_s", "nan").find("expected a finite number"), std::string::npos);
  EXPECT_NE(error("step_s", "1e999").find("expected a finite number"), std::string::npos);
  EXPECT_NE(error("plant_substeps", "2.5").find("expected a whole number"), std::string::npos);
  EXPECT_NE(error("plant_substeps", "99999999999").find("expected a whole number"),
            std::string::npos);
  EXPECT_NE(error("controller.type", "PID").find("expected one of ADRC, SLIDING_MODE, got 'PID'"),
            std::string::npos);
}

TEST(Overrides, AValueTheLoaderRefusesNamesTheFileTheOverridesAndTheField) {
  try {
    LoadScenarioWith(kPaper, {{"controller.type", "SLIDING_MODE"}, {"step_s", "-0.01"}});
    FAIL() << "a negative step was accepted";
  } catch (const ScenarioError& error) {
    EXPECT_EQ(error.source(), kPaper + " with controller.type=SLIDING_MODE, step_s=-0.01");
    EXPECT_EQ(error.line(), 0);  // the value came from the command line, not the file
    EXPECT_EQ(error.field_path(), "step_s");
  }
}

TEST(Overrides, FieldEqualsValueIsParsedAndChecked) {
  EXPECT_EQ(ParseFieldOverride("robot_defaults.formation.d_m=0.5"),
            (FieldOverride{"robot_defaults.formation.d_m", "0.5"}));
  EXPECT_EQ(ParseFieldOverride("name=a=b"), (FieldOverride{"name", "a=b"}));
  EXPECT_NE(ErrorOf([] { ParseFieldOverride("step_s"); }).find("expected FIELD=VALUE"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseFieldOverride("=1"); }).find("expected FIELD=VALUE"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseFieldOverride("stepp_s=1"); }).find("no field 'stepp_s'"),
            std::string::npos);
}

}  // namespace
}  // namespace convoy::scenario
