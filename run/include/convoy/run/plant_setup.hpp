#pragma once
// The plant of a scenario, built the same way by `convoy sim` and the plant process.
#include <memory>

#include "convoy/physics/plant.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::run {

enum class PlantKind { kModel, kBullet };
const char* ToString(PlantKind kind);

physics::BulletConfig MakeBulletConfig(const scenario::Scenario& scenario);
physics::SensorConfig MakeSensorConfig(const scenario::Scenario& scenario);
// Robots in scenario file order (index i = scenario.robots[i]). Throws std::invalid_argument
// when the plant rejects the configuration.
std::unique_ptr<physics::Plant> MakePlant(const scenario::Scenario& scenario, PlantKind kind);

}  // namespace convoy::run
