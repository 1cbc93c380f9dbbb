#pragma once
// Reusable round-trip measurement for DDS benchmarks: the raw ping-pong baseline
// (dds_pingpong.cpp: Pose -> WheelTorques between two participants) and, later, the convoy
// loop (plant publishes the poses of tick k -> agents answer torques of tick k).
//
//   TickAnswers answers(expected_per_tick);            // answers the sender waits for per tick
//   reader callback:  answers.Notify(torques.tick());  // on the DDS thread
//   RoundTripStats stats = MeasureRoundTrips(config,
//       [&](uint64_t tick) { answers.Begin(tick); },
//       [&](uint64_t tick) { /* publish everything of tick */ },
//       [&](uint64_t tick, auto timeout) { return answers.WaitFor(tick, timeout); });
//   std::puts(FormatStats(stats).c_str());
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace convoy::bench {

struct RoundTripStats {
  size_t count = 0;  // measured round trips (warm-up excluded)
  size_t lost = 0;   // round trips whose answer did not come within the timeout
  double min_us = 0, median_us = 0, p90_us = 0, p99_us = 0, max_us = 0, mean_us = 0;
};

// Nearest-rank percentiles of `round_trips_us` (consumed).
inline RoundTripStats Summarize(std::vector<double> round_trips_us, size_t lost) {
  RoundTripStats stats;
  stats.count = round_trips_us.size();
  stats.lost = lost;
  if (round_trips_us.empty()) return stats;
  std::sort(round_trips_us.begin(), round_trips_us.end());
  auto percentile = [&](double p) {
    const size_t rank = static_cast<size_t>(p * static_cast<double>(round_trips_us.size()));
    return round_trips_us[std::min(rank, round_trips_us.size() - 1)];
  };
  double sum = 0;
  for (double value : round_trips_us) sum += value;
  stats.min_us = round_trips_us.front();
  stats.median_us = percentile(0.50);
  stats.p90_us = percentile(0.90);
  stats.p99_us = percentile(0.99);
  stats.max_us = round_trips_us.back();
  stats.mean_us = sum / static_cast<double>(round_trips_us.size());
  return stats;
}

inline std::string FormatStats(const RoundTripStats& stats) {
  char line[256];
  std::snprintf(line, sizeof(line),
                "round trips: %zu (lost %zu)  median %.1f us  p90 %.1f us  p99 %.1f us  "
                "min %.1f us  max %.1f us  mean %.1f us",
                stats.count, stats.lost, stats.median_us, stats.p90_us, stats.p99_us, stats.min_us,
                stats.max_us, stats.mean_us);
  return line;
}

// How the sender waits for its answers: block on a condition variable (what a plant process
// does) or spin (the lowest latency, burns a core).
enum class WaitMode { kBlock, kSpin };

// Counts the answers to the tick in flight. Begin(tick) before sending tick; Notify(tick) from
// the answer callback (answers to other ticks -- late ones -- are ignored); WaitFor(tick) until
// `expected_per_tick` answers arrived or the timeout passed.
class TickAnswers {
 public:
  explicit TickAnswers(int expected_per_tick, WaitMode mode = WaitMode::kBlock)
      : expected_per_tick_(expected_per_tick), mode_(mode) {}

  void Begin(uint64_t tick) {
    std::lock_guard lock(mutex_);
    tick_in_flight_ = tick;
    answers_.store(0, std::memory_order_release);
  }

  void Notify(uint64_t tick) {
    bool complete = false;
    {
      std::lock_guard lock(mutex_);
      if (tick != tick_in_flight_) return;
      complete = answers_.fetch_add(1, std::memory_order_acq_rel) + 1 >= expected_per_tick_;
    }
    if (complete && mode_ == WaitMode::kBlock) answered_.notify_one();
  }

  bool WaitFor(uint64_t tick, std::chrono::nanoseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    if (mode_ == WaitMode::kSpin) {
      while (answers_.load(std::memory_order_acquire) < expected_per_tick_) {
        if (std::chrono::steady_clock::now() >= deadline) return false;
      }
      return true;
    }
    std::unique_lock lock(mutex_);
    return answered_.wait_until(lock, deadline, [&] {
      return tick_in_flight_ == tick && answers_.load() >= expected_per_tick_;
    });
  }

 private:
  const int expected_per_tick_;
  const WaitMode mode_;
  std::mutex mutex_;
  std::condition_variable answered_;
  uint64_t tick_in_flight_ = UINT64_MAX;
  std::atomic<int> answers_ = 0;
};

struct RoundTripConfig {
  int warmup_round_trips = 500;  // not measured (caches, allocations, discovery settling)
  int round_trips = 5000;        // measured
  std::chrono::milliseconds answer_timeout{500};  // a round trip slower than this is lost
  std::chrono::microseconds pause{0};             // idle time between round trips
};

// Runs warm-up + measured round trips with ticks 1, 2, ...: begin(tick), t0, send(tick),
// wait(tick, timeout) -> round trip = now - t0 (or lost). Returns the measured statistics.
template <typename BeginFn, typename SendFn, typename WaitFn>
RoundTripStats MeasureRoundTrips(const RoundTripConfig& config, BeginFn&& begin, SendFn&& send,
                                 WaitFn&& wait) {
  std::vector<double> round_trips_us;
  round_trips_us.reserve(static_cast<size_t>(config.round_trips));
  size_t lost = 0;
  const int total = config.warmup_round_trips + config.round_trips;
  for (int i = 0; i < total; ++i) {
    const uint64_t tick = static_cast<uint64_t>(i) + 1;
    begin(tick);
    const auto start = std::chrono::steady_clock::now();
    send(tick);
    const bool answered = wait(tick, config.answer_timeout);
    const auto stop = std::chrono::steady_clock::now();
    if (i >= config.warmup_round_trips) {
      if (answered) {
        round_trips_us.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
      } else {
        ++lost;
      }
    }
    if (config.pause.count() > 0) std::this_thread::sleep_for(config.pause);
  }
  return Summarize(std::move(round_trips_us), lost);
}

}  // namespace convoy::bench
