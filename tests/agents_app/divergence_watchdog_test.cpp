// DivergenceWatchdog: the error bound, the saturation window with a growing disturbance
// estimate, latching, Reset, and config validation.
#include "convoy/agents/app/divergence_watchdog.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>

namespace convoy::agents {
namespace {

using control::Vec3;
using domain::Role;
constexpr double kStep = 0.01;

TEST(DivergenceWatchdog, TripsOnASustainedFollowerDistanceErrorAndLatches) {
  DivergenceConfig config;
  config.max_error_m = 0.8;
  config.max_error_duration_s = 0.5;  // 50 steps
  config.min_error_growth_m = 0.0;    // the duration alone (growth: below)
  DivergenceWatchdog w(config, kStep);
  // Follower: only e_d (axis 0) counts; large angle errors do not.
  EXPECT_FALSE(w.Update(Role::kFollower, Vec3(0.79, 3.0, -3.0), Vec3::Zero(), false));
  // A transient past the bound for 50 steps that comes back: no trip.
  for (int k = 0; k < 50; ++k) {
    EXPECT_FALSE(w.Update(Role::kFollower, Vec3(-0.9, 0, 0), Vec3::Zero(), false)) << k;
  }
  EXPECT_FALSE(w.Update(Role::kFollower, Vec3(0.5, 0, 0), Vec3::Zero(), false));
  // Past it for 51 steps in a row: trips on the 51st.
  int tripped_at = -1;
  for (int k = 0; k < 60 && tripped_at < 0; ++k) {
    if (w.Update(Role::kFollower, Vec3(0.81 + 0.01 * k, 0, 0), Vec3::Zero(), false)) {
      tripped_at = k;
    }
  }
  EXPECT_EQ(tripped_at, 50);
  EXPECT_EQ(w.trip().cause, DivergenceTrip::Cause::kError);
  EXPECT_NEAR(w.trip().value, 1.31, 1e-12);
  EXPECT_DOUBLE_EQ(w.trip().bound, 0.8);
  // Latched: a good step does not clear it, and it reports the trip only once.
  EXPECT_FALSE(w.Update(Role::kFollower, Vec3::Zero(), Vec3::Zero(), false));
  EXPECT_TRUE(w.tripped());
  w.Reset();
  EXPECT_FALSE(w.tripped());
}

TEST(DivergenceWatchdog, TripsAtOncePastTheHardBound) {
  DivergenceWatchdog w(DivergenceConfig{}, kStep);  // 1 m for 10 s, 20 m at once
  EXPECT_FALSE(w.Update(Role::kFollower, Vec3(0.1, 0, 0), Vec3::Zero(), false));
  EXPECT_FALSE(w.Update(Role::kFollower, Vec3(19.9, 0, 0), Vec3::Zero(), false));
  EXPECT_TRUE(w.Update(Role::kFollower, Vec3(20.1, 0, 0), Vec3::Zero(), false));
  EXPECT_DOUBLE_EQ(w.trip().bound, 20.0);
  EXPECT_EQ(Describe(w.trip()), "error 20.100 m past its bound 20.000 m");
}

TEST(DivergenceWatchdog, LeaderPositionErrorIsTheNormOfXY) {
  DivergenceConfig config;
  config.max_error_duration_s = 0.0;  // at the first step past 1 m
  DivergenceWatchdog w(config, kStep);
  EXPECT_FALSE(w.Update(Role::kLeader, Vec3::Zero(), Vec3::Zero(), false));
  EXPECT_FALSE(w.Update(Role::kLeader, Vec3(0.7, 0.7, 2.0), Vec3::Zero(), false));   // 0.99
  EXPECT_TRUE(w.Update(Role::kLeader, Vec3(0.71, 0.71, 0.0), Vec3::Zero(), false));  // 1.004
}

// An error that only shrinks is not a divergence, however large: a follower resuming 71 m from
// its leader and closing in at 2 m/s for 30 s trips neither bound; the same error growing back
// past 20 m from its best does.
TEST(DivergenceWatchdog, ALargeErrorThatShrinksDoesNotTripAndOneThatGrowsDoes) {
  DivergenceWatchdog w(DivergenceConfig{}, kStep);
  for (int k = 0; k < 3000; ++k) {
    ASSERT_FALSE(w.Update(Role::kFollower, Vec3(71.0 - 0.02 * k, 0, 0), Vec3::Zero(), false)) << k;
  }
  int tripped_at = -1;
  for (int k = 0; k < 2000 && tripped_at < 0; ++k) {  // from 11 m back up
    if (w.Update(Role::kFollower, Vec3(11.0 + 0.02 * k, 0, 0), Vec3::Zero(), false)) {
      tripped_at = k;
    }
  }
  EXPECT_EQ(tripped_at, 451) << "the first step past 20 m: 11 + 0.02 k > 20";
  EXPECT_DOUBLE_EQ(w.trip().bound, 20.0);
}

TEST(DivergenceWatchdog, ALoopThatHeldTripsOnASmallerErrorSoonerButAStartTransientDoesNot) {
  DivergenceConfig config;               // settled: < 5 cm for 2 s, then > 25 cm for 2 s trips
  EXPECT_FALSE(config.settled_enabled);  // off by default (a re-insertion trips it)
  config.settled_enabled = true;
  DivergenceWatchdog start(config, kStep);
  // A start transient at 0.5 m for 8 s (never settled, never past 1 m): no trip.
  for (int k = 0; k < 800; ++k) {
    EXPECT_FALSE(start.Update(Role::kFollower, Vec3(0.5, 0, 0), Vec3::Zero(), false)) << k;
  }
  DivergenceWatchdog held(config, kStep);
  for (int k = 0; k < 201; ++k) held.Update(Role::kFollower, Vec3(0.01, 0, 0), Vec3::Zero(), false);
  // Then 0.3 m: 200 steps (2 s) are allowed, the 201st trips.
  int tripped_at = -1;
  for (int k = 0; k < 300 && tripped_at < 0; ++k) {
    if (held.Update(Role::kFollower, Vec3(0.3, 0, 0), Vec3::Zero(), false)) tripped_at = k;
  }
  EXPECT_EQ(tripped_at, 200);
  EXPECT_EQ(held.trip().cause, DivergenceTrip::Cause::kError);
  EXPECT_DOUBLE_EQ(held.trip().bound, 0.25);
  // Settling needs the full 2 s below 5 cm; Reset forgets it.
  DivergenceWatchdog brief(config, kStep);
  for (int k = 0; k < 150; ++k)
    brief.Update(Role::kFollower, Vec3(0.01, 0, 0), Vec3::Zero(), false);
  for (int k = 0; k < 400; ++k) {
    EXPECT_FALSE(brief.Update(Role::kFollower, Vec3(0.3, 0, 0), Vec3::Zero(), false)) << k;
  }
  held.Reset();
  for (int k = 0; k < 400; ++k) {
    EXPECT_FALSE(held.Update(Role::kFollower, Vec3(0.3, 0, 0), Vec3::Zero(), false)) << k;
  }
}

TEST(DivergenceWatchdog, NanErrorTrips) {
  DivergenceWatchdog w(DivergenceConfig{}, kStep);
  EXPECT_TRUE(w.Update(Role::kFollower, Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0),
                       Vec3::Zero(), false));
}

// The saturation test's mechanism on small numbers: a 1 s window (100 steps), > 50 %, a growth
// of > 10 (the defaults are stricter; see DivergenceConfig).
DivergenceConfig SmallSaturationWindow() {
  DivergenceConfig config;
  config.saturation_window_s = 1.0;
  config.max_saturated_fraction = 0.5;
  config.min_z_hat_growth = 10.0;
  return config;
}

TEST(DivergenceWatchdog, SaturationNeedsAFullWindowAndAGrowingEstimate) {
  DivergenceConfig config = SmallSaturationWindow();
  config.saturation_arm_s = 0.0;
  DivergenceWatchdog saturated_flat(config, kStep);
  DivergenceWatchdog saturated_growing(config, kStep);
  DivergenceWatchdog growing_unsaturated(config, kStep);
  int tripped_at = -1;
  for (int k = 0; k < 300; ++k) {
    const double z = 0.2 * k;  // grows 20 per window
    EXPECT_FALSE(saturated_flat.Update(Role::kLeader, Vec3::Zero(), Vec3(5.0, 0, 0), true));
    EXPECT_FALSE(growing_unsaturated.Update(Role::kLeader, Vec3::Zero(), Vec3(z, 0, 0),
                                            k % 2 == 0));  // exactly 50 %: not more
    if (saturated_growing.Update(Role::kLeader, Vec3::Zero(), Vec3(0, z, 0), true)) {
      tripped_at = k;
    }
  }
  EXPECT_EQ(tripped_at, 99);  // the first step with a full window
  EXPECT_EQ(saturated_growing.trip().cause, DivergenceTrip::Cause::kSaturation);
  EXPECT_DOUBLE_EQ(saturated_growing.trip().value, 1.0);
  EXPECT_NEAR(saturated_growing.trip().z_hat_to - saturated_growing.trip().z_hat_from, 19.8, 1e-9);
  EXPECT_NEAR(growing_unsaturated.saturated_fraction(), 0.5, 1e-12);
}

TEST(DivergenceWatchdog, SaturationIsArmedOnlyAfterTheStart) {
  DivergenceConfig config = SmallSaturationWindow();
  config.saturation_arm_s = 2.0;  // 200 steps after a (re)start
  DivergenceWatchdog w(config, kStep);
  int tripped_at = -1;
  for (int k = 0; k < 400 && tripped_at < 0; ++k) {
    if (w.Update(Role::kFollower, Vec3::Zero(), Vec3(0.5 * k, 0, 0), true)) tripped_at = k;
  }
  EXPECT_EQ(tripped_at, 199);
  w.Reset();  // a restart disarms it again
  EXPECT_FALSE(w.Update(Role::kFollower, Vec3::Zero(), Vec3(1000, 0, 0), true));
}

TEST(DivergenceWatchdog, RestartingTheSaturationTestDisarmsItButKeepsTheErrorHistory) {
  DivergenceConfig config = SmallSaturationWindow();
  config.saturation_arm_s = 2.0;      // 200 steps
  config.max_error_duration_s = 3.0;  // 300 steps past max_error_m (1 m) with growth
  DivergenceWatchdog w(config, kStep);
  // Armed and saturated at a growing estimate from step 150 on; restarted at step 180 (the
  // chain ahead changed): it trips 200 steps after the restart, not at step 200 as unrestarted.
  int tripped_at = -1;
  for (int k = 0; k < 500 && tripped_at < 0; ++k) {
    if (k == 180) w.RestartSaturationTest();
    if (w.Update(Role::kFollower, Vec3::Zero(), Vec3(0.5 * k, 0, 0), k >= 150)) tripped_at = k;
  }
  EXPECT_EQ(tripped_at, 379);
  EXPECT_EQ(w.trip().cause, DivergenceTrip::Cause::kSaturation);

  // The error bound counts on across a restart of the saturation test: 301 steps past it trip
  // the watchdog although the saturation test was restarted halfway.
  DivergenceWatchdog e(config, kStep);
  tripped_at = -1;
  e.Update(Role::kFollower, Vec3::Zero(), Vec3::Zero(), false);  // the smallest error: 0
  for (int k = 0; k < 400 && tripped_at < 0; ++k) {
    if (k == 150) e.RestartSaturationTest();
    if (e.Update(Role::kFollower, Vec3(2.0, 0, 0), Vec3::Zero(), false)) tripped_at = k;
  }
  EXPECT_EQ(tripped_at, 300);
  EXPECT_EQ(e.trip().cause, DivergenceTrip::Cause::kError);
}

TEST(DivergenceWatchdog, TheWindowSlides) {
  // Saturated for 1 s at a flat estimate, then unsaturated while the estimate grows: the
  // fraction falls as the old steps leave the window, so it never trips.
  DivergenceConfig config = SmallSaturationWindow();
  config.saturation_arm_s = 0.0;
  DivergenceWatchdog w(config, kStep);
  for (int k = 0; k < 100; ++k) w.Update(Role::kFollower, Vec3::Zero(), Vec3::Zero(), true);
  EXPECT_DOUBLE_EQ(w.saturated_fraction(), 1.0);
  for (int k = 0; k < 100; ++k) {
    EXPECT_FALSE(w.Update(Role::kFollower, Vec3::Zero(), Vec3(0.15 * k, 0, 0), false));
  }
  EXPECT_DOUBLE_EQ(w.saturated_fraction(), 0.0);
}

TEST(DivergenceWatchdog, DisabledNeverTripsAndOutIsIgnored) {
  DivergenceConfig off;
  off.enabled = false;
  DivergenceWatchdog w(off, kStep);
  EXPECT_FALSE(w.Update(Role::kFollower, Vec3(50.0, 0, 0), Vec3::Zero(), true));
  DivergenceWatchdog on(DivergenceConfig{}, kStep);
  EXPECT_FALSE(on.Update(Role::kOut, Vec3(50.0, 0, 0), Vec3::Zero(), true));
}

TEST(DivergenceWatchdog, ValidateNamesTheField) {
  const auto message = [](DivergenceConfig c) {
    try {
      c.Validate(kStep);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message(DivergenceConfig{}), "");
  DivergenceConfig c;
  c.max_error_m = 0.0;
  EXPECT_NE(message(c).find("max_error_m: expected"), std::string::npos) << message(c);
  c = {};
  c.saturation_window_s = 0.01;  // one step
  EXPECT_NE(message(c).find("saturation_window_s: expected"), std::string::npos) << message(c);
  c = {};
  c.max_saturated_fraction = 1.5;
  EXPECT_NE(message(c).find("max_saturated_fraction: expected (0, 1], got 1.5"), std::string::npos)
      << message(c);
  c = {};
  c.hard_error_m = 0.5;  // below max_error_m
  EXPECT_NE(message(c).find("hard_error_m: expected"), std::string::npos) << message(c);
  c = {};
  c.max_error_duration_s = -1.0;
  EXPECT_NE(message(c).find("max_error_duration_s: expected"), std::string::npos) << message(c);
  c = {};
  c.settled_max_error_m = 0.01;  // below settled_error_m
  EXPECT_NE(message(c).find("settled_max_error_m: expected"), std::string::npos) << message(c);
  c = {};
  c.settled_duration_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(c).find("settled_duration_s: expected"), std::string::npos) << message(c);
  c = {};
  c.saturation_arm_s = -1.0;
  EXPECT_NE(message(c).find("saturation_arm_s: expected"), std::string::npos) << message(c);
  c = {};
  c.min_z_hat_growth = -1.0;
  EXPECT_NE(message(c).find("min_z_hat_growth: expected"), std::string::npos) << message(c);
}

}  // namespace
}  // namespace convoy::agents
