#include "convoy/run/plant_setup.hpp"

#include <utility>
#include <vector>

namespace convoy::run {

const char* ToString(PlantKind kind) { return kind == PlantKind::kModel ? "model" : "bullet"; }

std::unique_ptr<physics::Plant> MakePlant(const scenario::Scenario& scenario, PlantKind kind) {
  std::vector<control::OmniParams> models;
  std::vector<physics::RobotState> initial;
  for (const scenario::RobotConfig& robot : scenario.robots) {
    models.push_back(robot.model);
    physics::RobotState state;
    state.q = robot.initial_pose;
    initial.push_back(state);
  }
  if (kind == PlantKind::kModel) {
    return std::make_unique<physics::ModelPlant>(std::move(models), std::move(initial),
                                                 scenario.world.substeps);
  }
  return std::make_unique<physics::BulletPlant>(std::move(models), std::move(initial),
                                                scenario.world);
}

}  // namespace convoy::run
