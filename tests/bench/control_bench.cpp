// Cost of one control step (LeaderStep, FollowerStep; GPIO-ADRC and super-twisting) and of the
// GPIO update alone (StepGpio). Target: <= 50 ns per follower step (BM_FollowerStep/adrc: formation
// geometry, observer and ADRC together), no more for a leader step. Global operator new is
// replaced by a counting version so that every benchmark reports allocations per step
// (expected 0; tests/control/allocation_test.cpp asserts it).
#include <benchmark/benchmark.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "allocation_counter.hpp"
#include "convoy/control/controller.hpp"
#include "convoy/control/gpio.hpp"
#include "convoy/control/trajectory.hpp"

namespace convoy::control {
namespace {

constexpr double kDt = 0.01;
constexpr std::size_t kSamples = 1024;  // power of two: index with a mask

// Measurements near the paper's Section 5.1 formation (leader on the Lissajous, follower about
// (0.4, pi/4) behind), varying every step so that nothing is constant-folded.
struct Inputs {
  std::array<Vec3, kSamples> q_leader, q_follower, q_reference, eta_reference;
};

const Inputs& SampleInputs() {
  static const Inputs inputs = [] {
    Inputs in;
    const Trajectory lissajous = Lissajous{};
    const FormationReference formation;
    for (std::size_t i = 0; i < kSamples; ++i) {
      const double t = static_cast<double>(i) * kDt;
      in.q_reference[i] = Evaluate(lissajous, t).q;
      in.q_leader[i] = in.q_reference[i] + Vec3(1e-3 * std::sin(t), 1e-3 * std::cos(t), 1e-3);
      in.eta_reference[i] = Evaluate(formation, t);
      const double bearing = in.q_leader[i][2] - kPi / 4;  // leader seen at alpha = pi/4
      in.q_follower[i] = in.q_leader[i] - Vec3(0.4 * std::cos(bearing), 0.4 * std::sin(bearing), 0);
    }
    return in;
  }();
  return inputs;
}

void ReportAllocations(benchmark::State& state, long allocations) {
  state.counters["allocs_per_step"] =
      static_cast<double>(allocations) / static_cast<double>(state.iterations());
}

void BM_LeaderStep(benchmark::State& state, ControllerKind kind) {
  const ControllerParams params = PaperLeaderParams(OmniParams{}, kind, kDt);
  const Inputs& in = SampleInputs();
  ControllerState controller;
  std::size_t i = 0;
  const long allocations_before = convoy::testing::AllocationCount();
  for (auto _ : state) {
    const ControlOutput out =
        LeaderStep(params, controller, in.q_leader[i], in.q_reference[i], kDt);
    benchmark::DoNotOptimize(out);
    i = (i + 1) & (kSamples - 1);
  }
  ReportAllocations(state, convoy::testing::AllocationCount() - allocations_before);
}

void BM_FollowerStep(benchmark::State& state, ControllerKind kind) {
  const ControllerParams params = PaperFollowerParams(OmniParams{}, kind, kDt);
  const Inputs& in = SampleInputs();
  ControllerState controller;
  std::size_t i = 0;
  const long allocations_before = convoy::testing::AllocationCount();
  for (auto _ : state) {
    const ControlOutput out = FollowerStep(params, controller, in.q_leader[i], in.q_follower[i],
                                           in.eta_reference[i], kDt);
    benchmark::DoNotOptimize(out);
    i = (i + 1) & (kSamples - 1);
  }
  ReportAllocations(state, convoy::testing::AllocationCount() - allocations_before);
}

void BM_StepGpio(benchmark::State& state) {
  const DiscreteGpio gpio = FollowerObserver(GpioPoles{}, kDt);
  const Inputs& in = SampleInputs();
  GpioState observer;
  ResetGpio(observer, Vec3::Zero());
  std::size_t i = 0;
  const long allocations_before = convoy::testing::AllocationCount();
  for (auto _ : state) {
    StepGpio(gpio, observer, in.q_leader[i] - in.q_reference[i], in.q_follower[i]);
    benchmark::DoNotOptimize(observer);
    i = (i + 1) & (kSamples - 1);
  }
  ReportAllocations(state, convoy::testing::AllocationCount() - allocations_before);
}

// The floor under BM_FollowerStep: the libm calls a follower step makes on the same inputs (the
// bearing's atan2, the heading's sine and cosine, the distance's square root), nothing else.
void BM_FollowerLibmCalls(benchmark::State& state) {
  const Inputs& in = SampleInputs();
  std::size_t i = 0;
  for (auto _ : state) {
    const double dx = in.q_leader[i].x() - in.q_follower[i].x();
    const double dy = in.q_leader[i].y() - in.q_follower[i].y();
    const double theta = in.q_follower[i].z();
    const std::array<double, 4> calls = {std::atan2(dy, dx), std::sin(theta), std::cos(theta),
                                         std::sqrt(dx * dx + dy * dy)};
    benchmark::DoNotOptimize(calls);
    i = (i + 1) & (kSamples - 1);
  }
}

BENCHMARK_CAPTURE(BM_LeaderStep, adrc, ControllerKind::kAdrc);
BENCHMARK_CAPTURE(BM_LeaderStep, sliding_mode, ControllerKind::kSlidingMode);
BENCHMARK_CAPTURE(BM_FollowerStep, adrc, ControllerKind::kAdrc);
BENCHMARK_CAPTURE(BM_FollowerStep, sliding_mode, ControllerKind::kSlidingMode);
BENCHMARK(BM_StepGpio);
BENCHMARK(BM_FollowerLibmCalls);

}  // namespace
}  // namespace convoy::control
