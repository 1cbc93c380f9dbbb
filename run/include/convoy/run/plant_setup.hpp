#pragma once
// The plant of a scenario, built the same way by `convoy sim` and the plant process.
#include <memory>

#include "convoy/physics/plant.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::run {

enum class PlantKind { kModel, kBullet };
const char* ToString(PlantKind kind);

// The plant of the scenario's robots and world (the model plant takes only world.substeps).
// Robots in scenario file order (index i = scenario.robots[i]). Throws std::invalid_argument
// when the plant rejects the configuration. The pose sensor's config is scenario.sensor.
std::unique_ptr<physics::Plant> MakePlant(const scenario::Scenario& scenario, PlantKind kind);

}  // namespace convoy::run
