// PoseSensor: truth without noise and latency, latency in whole ticks, seeded Gaussian noise.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "convoy/physics/plant.hpp"
#include "test_support.hpp"

namespace convoy::physics {
namespace {

using testing::Vec3;

RobotState Pose(int tick, std::size_t robot) {
  RobotState s;
  s.q = Vec3(0.01 * tick + robot, -0.02 * tick, 0.003 * tick * tick);
  return s;
}

TEST(PoseSensor, ZeroNoiseZeroLatencyIsTruth) {
  PoseSensor sensor(SensorConfig{}, 3, 0.01);
  EXPECT_EQ(sensor.latency_ticks(), 0u);
  for (int k = 0; k < 20; ++k) {
    for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(sensor.Measure(i, Pose(k, i)), Pose(k, i).q);
  }
}

TEST(PoseSensor, LatencyReturnsThePoseOfKTicksBefore) {
  SensorConfig config;
  config.latency_s = 0.03;  // three ticks of 0.01 s
  PoseSensor sensor(config, 2, 0.01);
  ASSERT_EQ(sensor.latency_ticks(), 3u);
  for (int k = 0; k < 30; ++k) {
    for (std::size_t i = 0; i < 2; ++i) {
      // Before three ticks have passed, the oldest pose recorded (the first one).
      const int expected_tick = k >= 3 ? k - 3 : 0;
      EXPECT_EQ(sensor.Measure(i, Pose(k, i)), Pose(expected_tick, i).q) << "tick " << k;
    }
  }
}

TEST(PoseSensor, LatencyIsRoundedToWholeTicks) {
  SensorConfig config;
  config.latency_s = 0.0049;
  EXPECT_EQ(PoseSensor(config, 1, 0.005).latency_ticks(), 1u);
  config.latency_s = 0.0124;
  EXPECT_EQ(PoseSensor(config, 1, 0.005).latency_ticks(), 2u);
}

TEST(PoseSensor, NoiseHasTheConfiguredStandardDeviation) {
  SensorConfig config;
  config.position_noise_stddev_m = 0.0005;  // the paper's motion capture: 0.5 mm
  config.angle_noise_stddev_rad = 0.002;
  config.seed = 42;
  PoseSensor sensor(config, 1, 0.005);
  const int n = 40000;
  Vec3 sum = Vec3::Zero(), sum_sq = Vec3::Zero();
  double xy = 0.0;
  for (int k = 0; k < n; ++k) {
    const Vec3 e = sensor.Measure(0, Pose(k, 0)) - Pose(k, 0).q;
    sum += e;
    sum_sq += e.cwiseProduct(e);
    xy += e[0] * e[1];
  }
  const Vec3 mean = sum / n;
  const Vec3 stddev = (sum_sq / n - mean.cwiseProduct(mean)).cwiseSqrt();
  const Vec3 expected(0.0005, 0.0005, 0.002);
  for (int k = 0; k < 3; ++k) {
    // Sample std of n Gaussians: relative standard error 1/sqrt(2n) = 0.35 %; allow ~6 sigma.
    EXPECT_NEAR(stddev[k], expected[k], 0.02 * expected[k]) << "axis " << k;
    EXPECT_NEAR(mean[k], 0.0, 5.0 * expected[k] / std::sqrt(n)) << "axis " << k;
  }
  EXPECT_NEAR(xy / n / (expected[0] * expected[1]), 0.0, 0.03);  // x and y independent
}

TEST(PoseSensor, SameSeedSameSequenceOtherSeedOther) {
  SensorConfig config;
  config.position_noise_stddev_m = 0.01;
  config.angle_noise_stddev_rad = 0.01;
  config.latency_s = 0.02;
  PoseSensor a(config, 3, 0.01), b(config, 3, 0.01);
  config.seed = 2;
  PoseSensor c(config, 3, 0.01);
  int differ = 0;
  for (int k = 0; k < 100; ++k) {
    for (std::size_t i = 0; i < 3; ++i) {
      const Vec3 ma = a.Measure(i, Pose(k, i));
      EXPECT_EQ(ma, b.Measure(i, Pose(k, i)));
      if (ma != c.Measure(i, Pose(k, i))) ++differ;
    }
  }
  EXPECT_EQ(differ, 300);
}

TEST(PoseSensor, RobotStreamsDoNotDependOnMeasurementOrder) {
  SensorConfig config;
  config.position_noise_stddev_m = 0.01;
  PoseSensor forward(config, 2, 0.01), backward(config, 2, 0.01);
  for (int k = 0; k < 10; ++k) {
    const Vec3 f0 = forward.Measure(0, Pose(k, 0)), f1 = forward.Measure(1, Pose(k, 1));
    const Vec3 b1 = backward.Measure(1, Pose(k, 1)), b0 = backward.Measure(0, Pose(k, 0));
    EXPECT_EQ(f0, b0);
    EXPECT_EQ(f1, b1);
    EXPECT_NE(f0 - Pose(k, 0).q, f1 - Pose(k, 1).q);  // and the robots' noises differ
  }
}

TEST(SensorConfig, ValidateNamesTheFieldOnBothSidesOfEachLimit) {
  using testing::Validated;
  SensorConfig config;
  EXPECT_EQ(Validated(config).field, "");
  double SensorConfig::*const non_negative[] = {&SensorConfig::position_noise_stddev_m,
                                                &SensorConfig::angle_noise_stddev_rad,
                                                &SensorConfig::latency_s};
  const char* names[] = {"position_noise_stddev_m", "angle_noise_stddev_rad", "latency_s"};
  for (int i = 0; i < 3; ++i) {
    config = SensorConfig{};
    config.*non_negative[i] = 0.0;
    EXPECT_EQ(Validated(config).field, "") << names[i];
    config.*non_negative[i] = -1e-12;
    EXPECT_EQ(Validated(config).field, names[i]);
  }
  EXPECT_EQ(Validated(config).problem, "expected a latency >= 0, got -1e-12");
  config.latency_s = NAN;
  EXPECT_EQ(Validated(config).what, "SensorConfig.latency_s: expected a finite number, got nan");
}

TEST(PoseSensor, RejectsBadConfig) {
  SensorConfig config;
  config.position_noise_stddev_m = -1.0;
  EXPECT_THROW(PoseSensor(config, 1, 0.01), std::invalid_argument);
  EXPECT_THROW(PoseSensor(SensorConfig{}, 0, 0.01), std::invalid_argument);
  EXPECT_THROW(PoseSensor(SensorConfig{}, 1, 0.0), std::invalid_argument);
  config = SensorConfig{};
  config.latency_s = NAN;
  EXPECT_THROW(PoseSensor(config, 1, 0.01), std::invalid_argument);
}

}  // namespace
}  // namespace convoy::physics
