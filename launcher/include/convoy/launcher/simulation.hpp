#pragma once
// `convoy sim`: a scenario run in one process, no DDS. Every robot runs the same AgentCore as
// its agent process would; the plant is the model of Eq. 2 (or Bullet). Lockstep: at tick k
// every agent sees the poses measured at tick k, answers with torques, then the plant steps.
// The run is accounted for by run::RunAccount (indices from the true poses), as a launch's is
// by the plant process.
#include <vector>

#include "convoy/run/plant_setup.hpp"
#include "convoy/run/run_sink.hpp"
#include "convoy/run/run_summary.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::launcher {

struct SimulationOptions {
  run::PlantKind plant = run::PlantKind::kModel;
  // Where every robot-tick and event goes besides the summary (ticks.csv, run.record, the
  // progress line); not owned.
  std::vector<run::RunSink*> sinks;
};

// Runs the whole scenario. Throws std::runtime_error if the scenario cannot be set up (the
// scenario itself was validated at load) or a sink cannot write.
run::RunSummary RunSimulation(const scenario::Scenario& scenario, const SimulationOptions& options);

}  // namespace convoy::launcher
