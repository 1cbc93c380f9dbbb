#pragma once
// The plant of a scenario, built the same way by `convoy sim` and the plant process.
#include <memory>

#include "convoy/plant/plant.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::deploy {

enum class PlantKind { kModel, kBullet };
const char* ToString(PlantKind kind);

plant::BulletConfig MakeBulletConfig(const scenario::Scenario& scenario);
plant::SensorConfig MakeSensorConfig(const scenario::Scenario& scenario);
// Robots in scenario file order (index i = scenario.robots[i]). Throws std::invalid_argument
// when the plant rejects the configuration.
std::unique_ptr<plant::Plant> MakePlant(const scenario::Scenario& scenario, PlantKind kind);

}  // namespace convoy::deploy
