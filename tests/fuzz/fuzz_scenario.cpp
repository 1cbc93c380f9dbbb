// Fuzzes the scenario loader: any bytes -> convoy::scenario::ParseScenario (the text-format
// parse against scenario.proto, then every check of the loader), as `convoy sim`, `convoy
// launch` and every process load a scenario file; and the same bytes -> ParseRobotFile, the
// robot config file that convoy-agent and convoy-driver load on a robot computer (same schema
// file, same checks).
//
// A failure is: a crash, a sanitizer report (ASan, UBSan), a leak, a timeout, or an exception
// other than the documented ScenarioError (it escapes, libFuzzer reports it). For a scenario the
// loader accepts ("validated once, at load"), also a throw or a broken promise from what the
// processes then do with it: one root, every robot in TopologicalOrder once, known leaders,
// unique ids, controller parameters that can be built, references that can be evaluated.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "convoy/control/trajectory.hpp"
#include "convoy/scenario/robot_file.hpp"
#include "convoy/scenario/scenario.hpp"
#include "fuzz_check.hpp"

namespace {

using convoy::scenario::RobotConfig;
using convoy::scenario::Scenario;

void UseAcceptedScenario(const Scenario& scenario) {
  CONVOY_FUZZ_CHECK(!scenario.robots.empty(), "an accepted scenario has a robot");
  CONVOY_FUZZ_CHECK(scenario.StepCount() >= 1, "an accepted scenario has a step");
  const int root_id = scenario.RootId();  // throws std::logic_error without a root
  const std::vector<int> order = scenario.TopologicalOrder();
  CONVOY_FUZZ_CHECK(order.size() == scenario.robots.size(),
                    "TopologicalOrder lists every robot of an accepted scenario once");
  CONVOY_FUZZ_CHECK(order.front() == root_id, "TopologicalOrder starts at the root");

  const double mid_s = scenario.duration_s / 2.0;
  for (const RobotConfig& robot : scenario.robots) {
    CONVOY_FUZZ_CHECK(&scenario.Robot(robot.id) == &robot, "robot ids are unique");
    if (robot.leader_id) scenario.Robot(*robot.leader_id);  // std::out_of_range if unknown
    // What every agent (and `convoy sim`) builds at start.
    convoy::scenario::LeaderParams(scenario, robot);
    convoy::scenario::FollowerParams(scenario, robot);
    robot.disturbance.Evaluate(0.0);
    robot.disturbance.Evaluate(mid_s);
    if (!robot.IsRoot()) convoy::control::Evaluate(robot.formation, mid_s);
    scenario.HostOfRobot(robot.id);
  }
  convoy::control::Evaluate(scenario.leader_trajectory, 0.0);
  convoy::control::Evaluate(scenario.leader_trajectory, mid_s);
  convoy::control::Evaluate(scenario.leader_trajectory, scenario.duration_s);
  scenario.BaseStation();
  scenario.HasNetworkFaults();
}

// What the agent and the driver do with an accepted robot file at start.
void UseAcceptedRobotFile(const convoy::scenario::RobotFile& robot) {
  using Protocol = convoy::scenario::MotorDriverConfig::Protocol;
  CONVOY_FUZZ_CHECK(robot.id > 0, "an accepted robot file has an id > 0");
  CONVOY_FUZZ_CHECK(robot.MaxTick() >= 1, "an accepted robot file has a step to run");
  convoy::scenario::LeaderParams(robot);
  convoy::scenario::FollowerParams(robot);
  if (robot.driver) {
    const std::size_t boards = robot.driver->protocol == Protocol::kOdriveAscii ? 2 : 1;
    CONVOY_FUZZ_CHECK(robot.driver->devices.size() == boards,
                      "an accepted driver block has one device per board");
    CONVOY_FUZZ_CHECK(robot.driver->dead_zone_pwm < robot.driver->max_pwm,
                      "an accepted PWM mapping can move a wheel");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    UseAcceptedRobotFile(convoy::scenario::ParseRobotFile(text, "fuzz-robot.pbtxt"));
  } catch (const convoy::scenario::ScenarioError&) {
    // refused, naming the line and the field: the documented outcome
  }
  Scenario scenario;
  try {
    scenario = convoy::scenario::ParseScenario(text, "fuzz.pbtxt");
  } catch (const convoy::scenario::ScenarioError&) {
    return 0;  // refused, naming the line and the field: the documented outcome
  }
  UseAcceptedScenario(scenario);
  return 0;
}
