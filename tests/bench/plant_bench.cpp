// Plant::Step throughput: robots on a grid 1 m apart (no contacts), sinusoidal torques, one
// Step of dt = 0.01 s (10 internal steps) per iteration. items_per_second = robot-steps per
// second; robot_substeps_per_s (robot-body internal steps per second) compares with the
// ~1.4 us per robot-body Bullet step measured on a 2-core host (docs/architecture.md; here there
// is no ground contact).
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "convoy/physics/plant.hpp"

namespace {

using convoy::control::OmniParams;
using convoy::control::Vec3;
using convoy::physics::BulletConfig;
using convoy::physics::BulletPlant;
using convoy::physics::ModelPlant;
using convoy::physics::Plant;
using convoy::physics::RobotState;

constexpr double kDt = 0.01;

std::vector<RobotState> Grid(int n) {
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  std::vector<RobotState> states(n);
  for (int i = 0; i < n; ++i) states[i].q = Vec3(i % side, i / side, 0.1 * i);
  return states;
}

void RunSteps(benchmark::State& state, Plant& plant, int substeps) {
  const std::size_t n = plant.size();
  std::vector<Vec3> tau(n), psi(n, Vec3(0.01, -0.01, 0.0));
  long k = 0;
  for (auto _ : state) {
    const double t = k++ * kDt;
    for (std::size_t i = 0; i < n; ++i) {
      tau[i] = Vec3(0.02 * std::sin(t + i), 0.02 * std::cos(t), -0.01 * std::sin(2 * t));
    }
    plant.Step(tau, psi, kDt);
    benchmark::DoNotOptimize(plant.state(n - 1));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(n));
  state.counters["robot_substeps_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * n * substeps, benchmark::Counter::kIsRate);
}

void BM_BulletPlantStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  BulletConfig config;  // 10 substeps
  config.viscous_friction_n_s_per_m = 0.2;
  BulletPlant plant(std::vector<OmniParams>(n), Grid(n), config);
  RunSteps(state, plant, config.substeps);
}

void BM_ModelPlantStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const int substeps = 10;
  ModelPlant plant(std::vector<OmniParams>(n), Grid(n), substeps);
  RunSteps(state, plant, substeps);
}

BENCHMARK(BM_BulletPlantStep)->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ModelPlantStep)->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMicrosecond);

}  // namespace
