#include "convoy/agents/app/agent_command_line.hpp"

#include <CLI/CLI.hpp>

namespace convoy::agents {

std::vector<std::string> AgentCommandLine::ToArgs() const {
  std::vector<std::string> args{"--robot-id", std::to_string(robot_id), "--scenario",
                                scenario_file};
  dds.AppendArgs(args);
  return args;
}

void AddAgentCommandLine(CLI::App& app, AgentCommandLine& command_line) {
  app.add_option("--robot-id", command_line.robot_id, "This robot's id in the scenario")
      ->required();
  app.add_option("--scenario", command_line.scenario_file,
                 "Scenario file (protobuf text, e.g. deploy/scenarios/paper-sim.pbtxt): this "
                 "robot's model, controller type and gains, step size")
      ->required();
  dds::AddDdsOptions(app, command_line.dds);
}

}  // namespace convoy::agents
