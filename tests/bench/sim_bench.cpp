// In-process simulation throughput (`convoy sim`): robot-steps per second for chains of N
// robots on the model plant (agent core + Eq. 2 RK4 plant), no CSV. items_per_second is the
// robot-step rate; compare N = 10 and 100 against N = 2 in the same run for the per-robot cost.
#include <benchmark/benchmark.h>

#include <cmath>
#include <sstream>

#include "convoy/launcher/simulation.hpp"
#include "convoy/scenario/scenario.hpp"

namespace {

// A chain of n robots on the paper's Lissajous curve, 0.4 m apart, followers at eta* defaults.
convoy::scenario::Scenario Chain(int n, double duration_s) {
  std::ostringstream text;
  text << "name: \"bench-chain-" << n << "\"\nstep_s: 0.01\nduration_s: " << duration_s
       << "\nleader_trajectory { lissajous { amplitude_x_m: 1 amplitude_y_m: 1 "
          "omega_x_rad_s: 0.20943951023931953 omega_y_rad_s: 0.41887902047863906 } }\n";
  for (int id = 1; id <= n; ++id) {
    // Followers start in formation: alpha = theta_F - beta = pi/4 puts the leader at bearing
    // -pi/4, so each follower sits 0.4 m up and to the left of its leader.
    const double s = 0.4 * (id - 1);
    text << "robot { id: " << id;
    if (id > 1) text << " leader_id: " << id - 1;
    text << " initial_pose { x_m: " << 1.0 - s * std::cos(0.7853981633974483)
         << " y_m: " << s * std::sin(0.7853981633974483) << " theta_rad: 0 } }\n";
  }
  return convoy::scenario::ParseScenario(text.str(), "bench");
}

void BM_SimulationChain(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const convoy::scenario::Scenario scenario = Chain(n, 2.0);
  const convoy::launcher::SimulationOptions options;
  std::int64_t robot_steps = 0;
  for (auto _ : state) {
    const convoy::run::RunSummary summary = convoy::launcher::RunSimulation(scenario, options);
    benchmark::DoNotOptimize(summary.per_robot.data());
    robot_steps += summary.ticks * n;
  }
  state.SetItemsProcessed(robot_steps);
  state.counters["robots"] = n;
}
BENCHMARK(BM_SimulationChain)->Arg(2)->Arg(10)->Arg(100)->Unit(benchmark::kMillisecond);

}  // namespace
