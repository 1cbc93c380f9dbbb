#pragma once
// The wall-clock schedule of the real-time plant, without a clock of its own (the caller passes
// the time, so a test can stall it at will): tick k is due at origin + (k - first) * period, an
// absolute schedule that does not drift with the loop's own run time.
//
// A tick that begins late by at most the stall threshold runs at once and the ticks after it
// catch up (sim time stays on the wall clock through the scheduler's ordinary hiccups). A tick
// that begins later than that is a stall of the plant itself (SIGSTOP, a host that swapped, a
// debugger): the schedule restarts at that tick, due now. The plant resumes from now instead of
// fast-forwarding through the lost wall time with the torques it held; the lost time is one
// stall (stalls(), stalled()), not a streak of deadline misses.
//
// No allocation, no throw after construction.
#include <chrono>
#include <cstdint>

namespace convoy::plant_app {

class RealtimePacer {
 public:
  using Clock = std::chrono::steady_clock;

  struct Config {
    Clock::duration period = std::chrono::milliseconds(10);
    // A tick beginning later than this after it was due is a stall (> 0).
    Clock::duration stall_threshold = std::chrono::milliseconds(50);
    // Throws std::invalid_argument ("expected X, got Y").
    void Validate() const;
  };

  // The threshold the plant uses: kStallPeriods periods, at least kMinStallThreshold (a 1 ms
  // period would otherwise call every scheduling hiccup a stall).
  static constexpr int kStallPeriods = 5;
  static constexpr Clock::duration kMinStallThreshold = std::chrono::milliseconds(50);
  static Config ForPeriod(Clock::duration period);

  explicit RealtimePacer(Config config);  // validates

  // Tick `first_tick` is due at `origin`, each later one a period after the one before.
  void Start(std::uint64_t first_tick, Clock::time_point origin);
  Clock::time_point Due(std::uint64_t tick) const;

  // Tick `tick` (>= the first) begins at `now`. If that is more than the stall threshold after
  // Due(tick), the schedule restarts with `tick` due at `now` and the lateness is returned (the
  // wall time the plant lost); otherwise zero.
  Clock::duration Begin(std::uint64_t tick, Clock::time_point now);

  std::uint64_t stalls() const { return stalls_; }
  Clock::duration stalled() const { return stalled_; }  // the wall time lost to stalls
  const Config& config() const { return config_; }

 private:
  Config config_;
  std::uint64_t first_tick_ = 0, stalls_ = 0;
  Clock::time_point origin_{};
  Clock::duration stalled_{};
};

}  // namespace convoy::plant_app
