#pragma once
// `convoy sim`: a scenario run in one process, no DDS. Every robot runs the same AgentCore as
// its agent process would; the plant is the model of Eq. 2 (or Bullet). Lockstep: at tick k
// every agent sees the poses measured at tick k, answers with torques, then the plant steps.
#include <functional>

#include "convoy/run/plant_setup.hpp"
#include "convoy/run/run_summary.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {

struct SimulationOptions {
  run::PlantKind plant = run::PlantKind::kModel;
  // Called for every robot at every tick (for ticks.csv); may be empty.
  std::function<void(const run::TickSample&)> on_sample;
  // Called about once per second of wall time with the sim time reached; may be empty.
  std::function<void(double sim_time_s, double wall_s)> on_progress;
};

// Runs the whole scenario. Throws std::runtime_error if the scenario cannot be set up (the
// scenario itself was validated at load); the loop itself never throws.
run::RunSummary RunSimulation(const scenario::Scenario& scenario, const SimulationOptions& options);

}  // namespace convoy::launcher
