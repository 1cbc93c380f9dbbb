#pragma once
// The waiting logic of one lockstep plant tick, without DDS and without a clock of its own (the
// caller passes the time): who the plant waits for, who answered, when to re-publish poses,
// when the deadline passed, and the deadline-miss counts and streaks per robot.
//
// One tick:  BeginTick(k, now) -> { OnAnswer(i, tick) ... Poll(now) } -> EndTick().
// A robot is waited for unless it is out (SetOut, from its assignment). Tick 0 is the startup
// tick: its deadline is the startup timeout (discovery, agents starting), and running out of it
// is a failure (kStartupTimeout), not a deadline miss. Ticks 1..warmup_ticks are the warm-up:
// their deadline is at least warmup_deadline, for agents whose first answers after tick 0 are
// slow on a loaded host (first writes, first allocations; a tick-1 miss was seen under load),
// since in lockstep a held torque breaks the equality with the in-process sim. Not thread-safe: the
// plant process guards it with its own mutex. No allocation after construction except Missing(); no
// throw.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "convoy/plant_app/miss_counter.hpp"

namespace convoy::plant_app {

class LockstepScheduler {
 public:
  using Clock = std::chrono::steady_clock;

  struct Config {
    std::size_t robots = 0;
    Clock::duration deadline = std::chrono::milliseconds(100);   // ticks k >= 1
    Clock::duration retry = std::chrono::milliseconds(20);       // pose re-publication period
    Clock::duration startup_timeout = std::chrono::seconds(30);  // tick 0
    std::uint64_t warmup_ticks = 0;                              // ticks 1..warmup_ticks
    Clock::duration warmup_deadline = std::chrono::seconds(2);   // their deadline, at least
    // Throws std::invalid_argument ("expected X, got Y").
    void Validate() const;
  };

  enum class Action {
    kWait,            // nothing to do before NextWakeup()
    kRetry,           // re-publish the poses of the missing robots now (see missing())
    kStep,            // every waited robot answered: step
    kDeadline,        // deadline passed (tick >= 1): EndTick() counts the misses, then step
    kStartupTimeout,  // tick 0 ran out of the startup timeout: the run cannot start
  };

  explicit LockstepScheduler(Config config);  // validates

  // Out robots (assignment ROLE_OUT) are not waited for. Takes effect at once; the plant
  // process applies assignments between ticks.
  void SetOut(std::size_t index, bool out);
  bool out(std::size_t index) const { return out_[index] != 0; }

  // Starts tick `tick` at `now`: nobody has answered yet.
  void BeginTick(std::uint64_t tick, Clock::time_point now);
  // Torques of robot `index` answering `tick` arrived. True if that is the first answer of the
  // current tick from that robot (a duplicate or an answer to another tick returns false).
  bool OnAnswer(std::size_t index, std::uint64_t tick);

  // What to do at `now`. kRetry also schedules the next retry (one retry per period).
  Action Poll(Clock::time_point now);
  // When Poll may next return something other than kWait: the next retry or the deadline.
  Clock::time_point NextWakeup() const;

  // Ends the current tick: every waited robot that did not answer is counted as a deadline
  // miss. Returns the number of misses of this tick.
  std::size_t EndTick();

  std::uint64_t tick() const { return tick_; }
  std::size_t size() const { return out_.size(); }
  bool answered(std::size_t index) const { return answered_[index] != 0; }
  bool waited(std::size_t index) const { return out_[index] == 0; }
  bool missing(std::size_t index) const { return waited(index) && !answered(index); }
  bool Complete() const;  // every waited robot answered the current tick
  // Indices of the missing robots (allocates: for messages, not the loop).
  std::vector<std::size_t> Missing() const;

  // After EndTick(): whether robot `index` missed the tick just ended, and whether that miss
  // started a new streak (the previous tick it answered, was out, or this is the first tick).
  bool missed(std::size_t index) const { return misses_.missed(index); }
  bool streak_started(std::size_t index) const { return misses_.streak_started(index); }
  std::uint64_t consecutive_misses(std::size_t index) const {
    return misses_.consecutive_misses(index);
  }
  std::uint64_t deadline_misses(std::size_t index) const { return misses_.deadline_misses(index); }
  std::uint64_t total_deadline_misses() const { return misses_.total(); }
  const MissCounter& misses() const { return misses_; }
  std::uint64_t retries() const { return retries_; }

 private:
  Config config_;
  std::vector<char> out_, answered_;
  MissCounter misses_;
  std::uint64_t tick_ = 0, retries_ = 0;
  Clock::time_point deadline_at_{}, next_retry_at_{};
};

}  // namespace convoy::plant_app
