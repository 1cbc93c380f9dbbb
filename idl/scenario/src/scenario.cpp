// The scenario structs' own behaviour: disturbance evaluation, topology queries, errors and
// controller parameters. The protobuf side (parsing, validation) is in loader.cpp.
#include "convoy/scenario/scenario.hpp"

#include <cmath>
#include <deque>
#include <sstream>
#include <string>
#include <utility>

#include "convoy/scenario/robot_file.hpp"

namespace convoy::scenario {
namespace {

std::string FormatError(const std::string& source, int line, int column,
                        const std::string& field_path, const std::string& problem) {
  std::ostringstream text;
  text << source;
  if (line > 0) text << ':' << line << ':' << column;
  text << ": ";
  if (!field_path.empty()) text << field_path << ": ";
  text << problem;
  return text.str();
}

}  // namespace

ScenarioError::ScenarioError(std::string source, int line, int column, std::string field_path,
                             std::string problem)
    : std::runtime_error(FormatError(source, line, column, field_path, problem)),
      source_(std::move(source)),
      line_(line),
      column_(column),
      field_path_(std::move(field_path)),
      problem_(std::move(problem)) {}

control::Vec3 Disturbance::Evaluate(double t_s) const {
  control::Vec3 psi = control::Vec3::Zero();
  if (!(t_s >= start_s && t_s < end_s)) return psi;
  for (int i = 0; i < 3; ++i) {
    double value = axis[i].constant;
    for (const SinusoidTerm& term : axis[i].terms) {
      value += term.amplitude * std::sin(term.omega_rad_s * t_s + term.phase_rad);
    }
    psi[i] = value;
  }
  return psi;
}

long Scenario::StepCount() const { return std::lround(duration_s / step_s); }

int Scenario::RootId() const {
  for (const RobotConfig& robot : robots) {
    if (robot.IsRoot()) return robot.id;
  }
  throw std::logic_error("scenario '" + name + "' has no root robot (it was not validated)");
}

const RobotConfig& Scenario::Robot(int id) const {
  for (const RobotConfig& robot : robots) {
    if (robot.id == id) return robot;
  }
  throw std::out_of_range("scenario '" + name + "': expected a robot id in the scenario, got " +
                          std::to_string(id));
}

std::vector<int> Scenario::FollowersOf(int id) const {
  std::vector<int> followers;
  for (const RobotConfig& robot : robots) {
    if (robot.leader_id == id) followers.push_back(robot.id);
  }
  return followers;
}

std::vector<int> Scenario::TopologicalOrder() const {
  std::vector<int> order;
  order.reserve(robots.size());
  std::deque<int> pending{RootId()};
  while (!pending.empty()) {
    const int id = pending.front();
    pending.pop_front();
    order.push_back(id);
    for (int follower : FollowersOf(id)) pending.push_back(follower);
  }
  return order;
}

control::ControllerParams LeaderParams(const Scenario& scenario, const RobotConfig& robot) {
  return LeaderParams(RobotFileFor(scenario, robot.id));
}

control::ControllerParams FollowerParams(const Scenario& scenario, const RobotConfig& robot) {
  return FollowerParams(RobotFileFor(scenario, robot.id));
}

}  // namespace convoy::scenario

namespace convoy::scenario {

const HostConfig* Scenario::HostOfRobot(int robot_id) const {
  for (const HostConfig& host : hosts) {
    for (int id : host.robot_ids) {
      if (id == robot_id) return &host;
    }
  }
  return nullptr;
}

const HostConfig* Scenario::BaseStation() const {
  for (const HostConfig& host : hosts) {
    if (host.base_station) return &host;
  }
  return nullptr;
}

bool Scenario::HasNetworkFaults() const {
  for (const Fault& fault : faults) {
    if (fault.IsNetwork()) return true;
  }
  return false;
}

}  // namespace convoy::scenario
