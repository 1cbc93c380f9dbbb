#pragma once
// One robot's own configuration as a plain struct, loaded from a robot config file (protobuf
// text, RobotFile in idl/scenario/scenario.proto; deploy/robots/*.pbtxt, installed as
// /etc/convoy/robot.pbtxt) and validated once, at load, with the scenario's errors
// ("<file>:<line>:<column>: <field.path>: expected X, got Y").
//
// What belongs to one robot: its id, physical parameters, controller and gains, its DDS
// settings, its motor driver and its pose source. What belongs to the formation (the chain,
// the references, the trajectory) stays in the scenario and reaches the robot's agent from the
// supervisor. Inside a launch every agent works from the RobotFile its scenario gives
// (RobotFileFor): the same struct, one code path.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "convoy/control/controller.hpp"
#include "convoy/control/omni_model.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::scenario {

inline constexpr char kPlantPoseSource[] = "convoy-plant";
// Where the package installs a robot computer's robot file: convoy-agent and convoy-driver read
// it when given neither --robot nor --scenario.
inline constexpr char kInstalledRobotFile[] = "/etc/convoy/robot.pbtxt";

struct RobotFile {
  std::string source_path;  // the file it was read from ("" when derived from a scenario)
  int id = 0;
  double step_s = 0.01;
  control::OmniParams model;
  ControllerConfig controller;
  DdsConfig dds;
  SecurityConfig security;
  std::optional<MotorDriverConfig> driver;  // none: a simulated plant moves the robot
  std::string pose_source = kPlantPoseSource;
  bool real_time = true;             // false: a lockstep plant waits for every answer
  std::optional<double> duration_s;  // none: runs until stopped

  // The last plant tick an agent accepts: duration_s / step_s, or unbounded.
  std::uint64_t MaxTick() const;
};

// Reads, parses and validates a robot config file; throws ScenarioError.
RobotFile LoadRobotFile(const std::filesystem::path& path);
RobotFile ParseRobotFile(std::string_view text, std::string_view source_name);

// Robot `id` of a scenario as its agent sees it in a launch: the scenario's step, model,
// controller, DDS and security, the plant as pose source, the plant's timing and the run's
// duration, no motor driver. Throws std::out_of_range for an id that is not in the scenario.
RobotFile RobotFileFor(const Scenario& scenario, int id);

// The robot's controller parameters in a role, discretised at its step_s.
control::ControllerParams LeaderParams(const RobotFile& robot);
control::ControllerParams FollowerParams(const RobotFile& robot);

}  // namespace convoy::scenario
