// RealtimePacer: the real-time plant's absolute schedule and its stall rule, on a clock the test
// drives (no sleeping).
#include "convoy/plant_app/realtime_pacer.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>

namespace convoy::plant_app {
namespace {

using std::chrono::milliseconds;
using Clock = RealtimePacer::Clock;

const Clock::time_point kT0 = Clock::time_point{} + std::chrono::hours(1);

TEST(RealtimePacer, RejectsInvalidConfig) {
  EXPECT_THROW(RealtimePacer({milliseconds(0), milliseconds(50)}), std::invalid_argument);
  EXPECT_THROW(RealtimePacer({milliseconds(10), milliseconds(0)}), std::invalid_argument);
}

TEST(RealtimePacer, ThresholdIsAFewPeriodsAndNeverBelowTheMinimum) {
  EXPECT_EQ(RealtimePacer::ForPeriod(milliseconds(20)).stall_threshold,
            RealtimePacer::kStallPeriods * milliseconds(20));
  EXPECT_EQ(RealtimePacer::ForPeriod(milliseconds(1)).stall_threshold,
            RealtimePacer::kMinStallThreshold);
}

TEST(RealtimePacer, TicksAreDueOnAnAbsoluteScheduleThatDoesNotDriftWithLateness) {
  RealtimePacer pacer({milliseconds(10), milliseconds(50)});
  pacer.Start(1, kT0);
  for (std::uint64_t k = 1; k <= 1000; ++k) {
    ASSERT_EQ(pacer.Due(k), kT0 + static_cast<int>(k - 1) * milliseconds(10));
    // Every tick begins 7 ms late (within the threshold): no stall, and the schedule stays put.
    ASSERT_EQ(pacer.Begin(k, pacer.Due(k) + milliseconds(7)), Clock::duration::zero()) << k;
  }
  EXPECT_EQ(pacer.Due(1001), kT0 + milliseconds(10000));
  EXPECT_EQ(pacer.stalls(), 0u);
}

TEST(RealtimePacer, LatenessAtTheThresholdIsCaughtUpNotAStall) {
  RealtimePacer pacer({milliseconds(10), milliseconds(50)});
  pacer.Start(1, kT0);
  EXPECT_EQ(pacer.Begin(5, pacer.Due(5) + milliseconds(50)), Clock::duration::zero());
  // The next ticks are already due: they run back to back until the schedule is caught up.
  EXPECT_LT(pacer.Due(6), pacer.Due(5) + milliseconds(50));
  EXPECT_EQ(pacer.stalls(), 0u);
}

TEST(RealtimePacer, AStallResumesFromNowAndIsCountedOnce) {
  RealtimePacer pacer({milliseconds(10), milliseconds(50)});
  pacer.Start(1, kT0);
  for (std::uint64_t k = 1; k < 100; ++k) pacer.Begin(k, pacer.Due(k));
  // SIGSTOP for 4 s just before tick 100.
  const Clock::time_point woke = pacer.Due(100) + std::chrono::seconds(4);
  EXPECT_EQ(pacer.Begin(100, woke), std::chrono::seconds(4));
  EXPECT_EQ(pacer.stalls(), 1u);
  EXPECT_EQ(pacer.stalled(), std::chrono::seconds(4));
  // Resumed from now: tick 101 is one period after the wake-up, not 4 s in the past (which
  // would fast-forward 400 ticks with the torques held).
  EXPECT_EQ(pacer.Due(101), woke + milliseconds(10));
  for (std::uint64_t k = 101; k < 600; ++k) {
    ASSERT_EQ(pacer.Begin(k, pacer.Due(k) + milliseconds(1)), Clock::duration::zero()) << k;
  }
  EXPECT_EQ(pacer.stalls(), 1u);
  // A second stall adds to the first.
  EXPECT_EQ(pacer.Begin(600, pacer.Due(600) + milliseconds(300)), milliseconds(300));
  EXPECT_EQ(pacer.stalls(), 2u);
  EXPECT_EQ(pacer.stalled(), std::chrono::seconds(4) + milliseconds(300));
}

}  // namespace
}  // namespace convoy::plant_app
