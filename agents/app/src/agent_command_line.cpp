#include "convoy/agents/app/agent_command_line.hpp"

#include <CLI/CLI.hpp>

namespace convoy::agents {

std::vector<std::string> AgentCommandLine::ToArgs() const {
  std::vector<std::string> args;
  if (!robot_file.empty()) args.insert(args.end(), {"--robot", robot_file});
  if (robot_id != 0) args.insert(args.end(), {"--robot-id", std::to_string(robot_id)});
  if (!scenario_file.empty()) args.insert(args.end(), {"--scenario", scenario_file});
  dds.AppendArgs(args);
  return args;
}

void AddAgentCommandLine(CLI::App& app, AgentCommandLine& command_line) {
  CLI::Option* robot =
      app.add_option("--robot", command_line.robot_file,
                     "Robot config file (protobuf text, e.g. /etc/convoy/robot.pbtxt or "
                     "deploy/robots/robot-1.pbtxt): this robot's id, model, controller and gains, "
                     "step, DDS settings and pose source")
          ->check(CLI::ExistingFile);
  CLI::Option* scenario =
      app.add_option("--scenario", command_line.scenario_file,
                     "Instead of --robot: a scenario file (protobuf text, e.g. "
                     "deploy/scenarios/paper-sim.pbtxt) and --robot-id, as in a launch")
          ->excludes(robot);
  app.add_option("--robot-id", command_line.robot_id,
                 "This robot's id in the scenario (with --robot: must be the file's, if given)");
  robot->excludes(scenario);
  dds::AddDdsOptions(app, command_line.dds);
}

}  // namespace convoy::agents
