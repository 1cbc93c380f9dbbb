#include "convoy/plant_app/lockstep_scheduler.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>

namespace convoy::plant_app {
namespace {

using namespace std::chrono_literals;
using Action = LockstepScheduler::Action;
using Clock = LockstepScheduler::Clock;

LockstepScheduler::Config Config3() {
  LockstepScheduler::Config config;
  config.robots = 3;
  config.deadline = 100ms;
  config.retry = 20ms;
  config.startup_timeout = 1s;
  return config;
}

TEST(LockstepScheduler, RejectsInvalidConfig) {
  LockstepScheduler::Config config = Config3();
  config.robots = 0;
  EXPECT_THROW(LockstepScheduler{config}, std::invalid_argument);
  config = Config3();
  config.deadline = 0ms;
  EXPECT_THROW(LockstepScheduler{config}, std::invalid_argument);
  config = Config3();
  config.retry = -1ms;
  EXPECT_THROW(LockstepScheduler{config}, std::invalid_argument);
}

TEST(LockstepScheduler, StepsOnceEveryRobotAnswered) {
  LockstepScheduler s(Config3());
  const Clock::time_point t0{};
  s.BeginTick(5, t0);
  EXPECT_EQ(s.Poll(t0), Action::kWait);
  EXPECT_TRUE(s.OnAnswer(0, 5));
  EXPECT_FALSE(s.OnAnswer(0, 5));  // duplicate
  EXPECT_FALSE(s.OnAnswer(1, 4));  // an older tick does not count
  EXPECT_TRUE(s.OnAnswer(2, 5));
  EXPECT_FALSE(s.Complete());
  EXPECT_EQ(s.Poll(t0 + 1ms), Action::kWait);
  EXPECT_TRUE(s.OnAnswer(1, 5));
  EXPECT_TRUE(s.Complete());
  EXPECT_EQ(s.Poll(t0 + 1ms), Action::kStep);
  EXPECT_EQ(s.EndTick(), 0u);
  EXPECT_EQ(s.total_deadline_misses(), 0u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_FALSE(s.missed(i));
}

TEST(LockstepScheduler, RetriesThenCountsADeadlineMissAndAStreak) {
  LockstepScheduler s(Config3());
  Clock::time_point t{};
  s.BeginTick(1, t);
  s.OnAnswer(0, 1);
  s.OnAnswer(2, 1);
  EXPECT_EQ(s.NextWakeup(), t + 20ms);
  EXPECT_EQ(s.Poll(t + 19ms), Action::kWait);
  EXPECT_EQ(s.Poll(t + 20ms), Action::kRetry);
  EXPECT_TRUE(s.missing(1));
  EXPECT_FALSE(s.missing(0));
  EXPECT_EQ(s.Missing(), std::vector<std::size_t>{1});
  EXPECT_EQ(s.Poll(t + 21ms), Action::kWait);  // one retry per period
  EXPECT_EQ(s.NextWakeup(), t + 40ms);
  EXPECT_EQ(s.Poll(t + 75ms), Action::kRetry);  // late poll: one retry, not three
  EXPECT_EQ(s.Poll(t + 76ms), Action::kWait);
  EXPECT_EQ(s.NextWakeup(), t + 80ms);
  EXPECT_EQ(s.Poll(t + 100ms), Action::kDeadline);
  EXPECT_EQ(s.EndTick(), 1u);
  EXPECT_TRUE(s.missed(1));
  EXPECT_TRUE(s.streak_started(1));
  EXPECT_EQ(s.consecutive_misses(1), 1u);

  // Second tick missed too: same streak, no new start.
  t += 100ms;
  s.BeginTick(2, t);
  s.OnAnswer(0, 2);
  s.OnAnswer(2, 2);
  EXPECT_EQ(s.Poll(t + 100ms), Action::kDeadline);
  s.EndTick();
  EXPECT_TRUE(s.missed(1));
  EXPECT_FALSE(s.streak_started(1));
  EXPECT_EQ(s.consecutive_misses(1), 2u);
  EXPECT_EQ(s.deadline_misses(1), 2u);

  // Answers again: the streak ends; the next miss starts a new one.
  s.BeginTick(3, t);
  for (std::size_t i = 0; i < 3; ++i) s.OnAnswer(i, 3);
  EXPECT_EQ(s.Poll(t), Action::kStep);
  s.EndTick();
  EXPECT_FALSE(s.missed(1));
  EXPECT_EQ(s.consecutive_misses(1), 0u);
  s.BeginTick(4, t);
  s.OnAnswer(0, 4);
  s.OnAnswer(2, 4);
  EXPECT_EQ(s.Poll(t + 100ms), Action::kDeadline);
  s.EndTick();
  EXPECT_TRUE(s.streak_started(1));
  EXPECT_EQ(s.deadline_misses(1), 3u);
  EXPECT_EQ(s.deadline_misses(0), 0u);
  EXPECT_EQ(s.total_deadline_misses(), 3u);
}

TEST(LockstepScheduler, WarmUpTicksWaitAtLeastTheWarmUpDeadline) {
  LockstepScheduler::Config config = Config3();
  config.warmup_ticks = 2;
  config.warmup_deadline = 500ms;
  LockstepScheduler s(config);
  Clock::time_point t{};
  for (std::uint64_t tick = 1; tick <= 3; ++tick) {
    s.BeginTick(tick, t);
    s.OnAnswer(0, tick);
    s.OnAnswer(2, tick);
    const auto deadline = tick <= 2 ? 500ms : 100ms;
    EXPECT_EQ(s.NextWakeup(), t + 20ms) << "tick " << tick;  // retries as usual
    EXPECT_NE(s.Poll(t + deadline - 1ms), Action::kDeadline) << "tick " << tick;
    EXPECT_EQ(s.Poll(t + deadline), Action::kDeadline) << "tick " << tick;
    EXPECT_EQ(s.EndTick(), 1u);
    t += deadline;
  }
  EXPECT_EQ(s.deadline_misses(1), 3u);
  // A deadline longer than the warm-up's stays.
  config.deadline = 800ms;
  LockstepScheduler longer(config);
  longer.BeginTick(1, Clock::time_point{});
  EXPECT_NE(longer.Poll(Clock::time_point{} + 799ms), Action::kDeadline);
  EXPECT_EQ(longer.Poll(Clock::time_point{} + 800ms), Action::kDeadline);
  config.warmup_deadline = 0ms;
  EXPECT_THROW(LockstepScheduler{config}, std::invalid_argument);
}

TEST(LockstepScheduler, OutRobotIsNotWaitedFor) {
  LockstepScheduler s(Config3());
  const Clock::time_point t{};
  s.SetOut(1, true);
  s.BeginTick(7, t);
  s.OnAnswer(0, 7);
  s.OnAnswer(2, 7);
  EXPECT_TRUE(s.Complete());
  EXPECT_EQ(s.Poll(t), Action::kStep);
  EXPECT_EQ(s.EndTick(), 0u);
  EXPECT_FALSE(s.missed(1));
  // Back in: waited for again, even within the tick.
  s.BeginTick(8, t);
  s.OnAnswer(0, 8);
  s.OnAnswer(2, 8);
  s.SetOut(1, false);
  EXPECT_EQ(s.Poll(t), Action::kWait);
  // Out while waiting: no longer waited for.
  s.SetOut(1, true);
  EXPECT_EQ(s.Poll(t), Action::kStep);
}

TEST(LockstepScheduler, StartupTimeoutNamesTheRobotsThatNeverAnswered) {
  LockstepScheduler s(Config3());
  const Clock::time_point t{};
  s.BeginTick(0, t);
  s.OnAnswer(1, 0);
  EXPECT_EQ(s.Poll(t + 100ms), Action::kRetry);  // tick 0 does not use the tick deadline
  EXPECT_EQ(s.Poll(t + 999ms), Action::kRetry);
  EXPECT_EQ(s.Poll(t + 1s), Action::kStartupTimeout);
  EXPECT_EQ(s.Missing(), (std::vector<std::size_t>{0, 2}));
}

TEST(LockstepScheduler, AllOutStepsAtOnce) {
  LockstepScheduler s(Config3());
  for (std::size_t i = 0; i < 3; ++i) s.SetOut(i, true);
  s.BeginTick(0, Clock::time_point{});
  EXPECT_EQ(s.Poll(Clock::time_point{}), Action::kStep);
}

}  // namespace
}  // namespace convoy::plant_app
