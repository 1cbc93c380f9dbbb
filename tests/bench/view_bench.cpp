// What the live view costs the plant's loop: the ConvoyView sink's time per tick of N robots
// (every robot-tick copied; at most 30 times a second a copy of the tick handed to the network
// thread, which builds the JSON there), against the ticks.csv writer's (a sink every run has,
// writing to /dev/null) in the same run. No client is connected: what a client adds runs on
// the server's thread, not the loop's.
#include <benchmark/benchmark.h>

#include <cmath>

#include "convoy/domain/robot_tick.hpp"
#include "convoy/run/tick_csv.hpp"
#include "convoy/view/convoy_view.hpp"

namespace {

std::vector<convoy::domain::RobotTick> Ticks(int n) {
  std::vector<convoy::domain::RobotTick> ticks(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    convoy::domain::RobotTick& tick = ticks[static_cast<std::size_t>(i)];
    tick.robot_id = i + 1;
    tick.leader_id = i;
    tick.role = i == 0 ? convoy::domain::Role::kLeader : convoy::domain::Role::kFollower;
    tick.q = convoy::control::Vec3(0.1 * i, -0.2 * i, 0.3);
    tick.reference = convoy::control::Vec3(0.4, 0.785, 0.3);
  }
  return ticks;
}

template <typename Sink>
void FeedTicks(benchmark::State& state, Sink& sink) {
  std::vector<convoy::domain::RobotTick> ticks = Ticks(static_cast<int>(state.range(0)));
  double t_s = 0.0;
  for (auto _ : state) {
    for (convoy::domain::RobotTick& tick : ticks) {
      tick.t_s = t_s;
      sink.OnRobotTick(tick);
    }
    t_s += 0.01;
    sink.OnTickEnd(t_s);
  }
  state.SetItemsProcessed(state.iterations());  // ticks
  state.counters["robots"] = static_cast<double>(state.range(0));
}

void BM_ViewSinkTick(benchmark::State& state) {
  std::vector<int> ids;
  for (int i = 1; i <= state.range(0); ++i) ids.push_back(i);
  convoy::view::ConvoyView view("127.0.0.1", 0, "bench", ids);
  FeedTicks(state, view);
  state.counters["published"] = static_cast<double>(view.ticks_published());
}
BENCHMARK(BM_ViewSinkTick)->Arg(4)->Arg(32);

void BM_TickCsvSinkTick(benchmark::State& state) {
  convoy::run::TickCsvWriter csv("/dev/null");
  FeedTicks(state, csv);
}
BENCHMARK(BM_TickCsvSinkTick)->Arg(4)->Arg(32);

}  // namespace
