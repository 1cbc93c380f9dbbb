#pragma once
// The command line `convoy launch` gives convoy-agent, as a struct: the launcher writes it with
// ToArgs(), the agent's main reads it with AddAgentCommandLine(), so the two cannot drift (a
// round-trip test holds them together). The options a launch leaves at their defaults
// (--stale-ms, --leader-wait-ms) are the main's own.
#include <string>
#include <vector>

#include "convoy/dds/dds_options.hpp"

namespace CLI {
class App;
}  // namespace CLI

namespace convoy::agents {

struct AgentCommandLine {
  std::string robot_file;     // --robot: this robot's config file (on a robot computer)
  int robot_id = 0;           // --robot-id: a robot of the scenario
  std::string scenario_file;  // --scenario: this robot's model, controller and gains
  dds::DdsOptions dds;        // defaults: the scenario's dds.domain_id and dds.profile

  std::vector<std::string> ToArgs() const;
  bool operator==(const AgentCommandLine&) const = default;
};

// Registers --robot, --robot-id and --scenario (either --robot, or --scenario and --robot-id)
// and the DDS options, bound to `command_line`.
void AddAgentCommandLine(CLI::App& app, AgentCommandLine& command_line);

}  // namespace convoy::agents
