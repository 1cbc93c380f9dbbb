// convoy::mocap, analytically: rotations built from known yaw, pitch and roll give back the yaw
// and the tilt acos(cos(pitch) cos(roll)); a tilt just under the limit is valid and just over it
// is not; the frame transform; every kind of malformed datagram is refused with its reason and
// counted; the core's validity, ordering, loss and frame-counter rules.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "convoy/control/angles.hpp"
#include "convoy/mocap/mocap_core.hpp"
#include "convoy/mocap/planar.hpp"
#include "convoy/mocap/udp_datagram.hpp"

namespace convoy::mocap {
namespace {

using control::kPi;

TEST(Planar, YawRoundTripsForEveryRollAndPitch) {
  int checked = 0;
  for (double yaw = -3.1; yaw <= 3.1; yaw += 0.37) {
    for (double pitch = -0.3; pitch <= 0.3; pitch += 0.15) {
      for (double roll = -0.3; roll <= 0.3; roll += 0.15) {
        const PlanarPose pose = ToPlanar(1.5, -2.0, FromYawPitchRoll(yaw, pitch, roll), 1.5);
        ASSERT_EQ(pose.status, PlanarStatus::kOk);
        EXPECT_NEAR(control::WrapAngle(pose.theta_rad - yaw), 0.0, 1e-12)
            << yaw << " " << pitch << " " << roll;
        EXPECT_NEAR(pose.tilt_rad, std::acos(std::cos(pitch) * std::cos(roll)), 1e-9);
        EXPECT_EQ(pose.x_m, 1.5);
        EXPECT_EQ(pose.y_m, -2.0);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 400);
}

TEST(Planar, AFlatBodyHasZeroTiltAndItsYawExactly) {
  const PlanarPose pose = ToPlanar(0.0, 0.0, FromYawPitchRoll(kPi / 3, 0.0, 0.0), 0.35);
  EXPECT_EQ(pose.status, PlanarStatus::kOk);
  EXPECT_NEAR(pose.theta_rad, kPi / 3, 1e-15);
  EXPECT_NEAR(pose.tilt_rad, 0.0, 1e-15);
  // Yaw pi: the wrap gives +pi, never -pi.
  EXPECT_NEAR(ToPlanar(0, 0, Quaternion{0, 0, 1, 0}, 0.35).theta_rad, kPi, 1e-15);
}

TEST(Planar, TiltJustUnderTheLimitIsValidJustOverIsNot) {
  const double limit = 0.35;
  for (const double yaw : {0.0, 1.0, -2.5}) {
    EXPECT_EQ(ToPlanar(0, 0, FromYawPitchRoll(yaw, limit - 1e-6, 0.0), limit).status,
              PlanarStatus::kOk);
    EXPECT_EQ(ToPlanar(0, 0, FromYawPitchRoll(yaw, 0.0, -(limit - 1e-6)), limit).status,
              PlanarStatus::kOk);
    const PlanarPose over = ToPlanar(0, 0, FromYawPitchRoll(yaw, limit + 1e-6, 0.0), limit);
    EXPECT_EQ(over.status, PlanarStatus::kTilted);
    EXPECT_NEAR(over.theta_rad, yaw, 1e-12);  // still filled in
    EXPECT_EQ(ToPlanar(0, 0, FromYawPitchRoll(yaw, 0.0, limit + 1e-6), limit).status,
              PlanarStatus::kTilted);
    // Upside down.
    EXPECT_EQ(ToPlanar(0, 0, FromYawPitchRoll(yaw, 0.0, kPi), limit).status, PlanarStatus::kTilted);
  }
}

TEST(Planar, BadQuaternionsAndPositionsAreRefused) {
  EXPECT_EQ(ToPlanar(0, 0, Quaternion{0, 0, 0, 0}, 0.35).status, PlanarStatus::kBadQuaternion);
  EXPECT_EQ(ToPlanar(0, 0, Quaternion{0, 0, 0, 1.01}, 0.35).status, PlanarStatus::kBadQuaternion);
  EXPECT_EQ(ToPlanar(0, 0, Quaternion{NAN, 0, 0, 1}, 0.35).status, PlanarStatus::kBadQuaternion);
  EXPECT_EQ(ToPlanar(0, 0, Quaternion{0, 0, 0, INFINITY}, 0.35).status,
            PlanarStatus::kBadQuaternion);
  EXPECT_EQ(ToPlanar(NAN, 0, Quaternion{}, 0.35).status, PlanarStatus::kNotFinite);
  EXPECT_EQ(ToPlanar(0, INFINITY, Quaternion{}, 0.35).status, PlanarStatus::kNotFinite);
  // A float-rounded unit quaternion is fine.
  EXPECT_EQ(ToPlanar(0, 0, Quaternion{0, 0, 0, 1.0 + 1e-7}, 0.35).status, PlanarStatus::kOk);
}

TEST(Planar, FrameTransformRotatesThenShifts) {
  PlanarPose pose;
  pose.x_m = 1.0;
  pose.y_m = 0.0;
  pose.theta_rad = 3.0;
  const FrameTransform identity;
  const PlanarPose same = identity.Apply(pose);
  EXPECT_EQ(same.x_m, 1.0);
  EXPECT_EQ(same.y_m, 0.0);
  EXPECT_EQ(same.theta_rad, 3.0);
  const PlanarPose moved = FrameTransform{10.0, -1.0, kPi / 2}.Apply(pose);
  EXPECT_NEAR(moved.x_m, 10.0, 1e-12);
  EXPECT_NEAR(moved.y_m, 0.0, 1e-12);
  EXPECT_NEAR(moved.theta_rad, control::WrapAngle(3.0 + kPi / 2), 1e-12);
  EXPECT_LE(moved.theta_rad, kPi);
}

// ---- datagrams ----

TEST(Datagram, AWellFormedOneParsesExactly) {
  Measurement m;
  ASSERT_EQ(ParseDatagram("convoy-mocap/1 robot_1 1700000000123456789 1.25 -0.5 0.02 0 0 "
                          "0.7071067811865476 0.7071067811865476\n",
                          m),
            DatagramError::kNone);
  EXPECT_EQ(m.body, "robot_1");
  EXPECT_EQ(m.stamp_ns, 1700000000123456789);
  EXPECT_EQ(m.x_m, 1.25);
  EXPECT_EQ(m.y_m, -0.5);
  EXPECT_EQ(m.z_m, 0.02);
  EXPECT_EQ(m.q.z, 0.7071067811865476);
  // Several spaces, \r\n, exponents.
  ASSERT_EQ(ParseDatagram("convoy-mocap/1  b 1   1e-3 2E2 0 0 0 0 1\r\n", m), DatagramError::kNone);
  EXPECT_EQ(m.x_m, 1e-3);
  EXPECT_EQ(m.y_m, 200.0);
}

TEST(Datagram, EveryMalformedKindIsRefusedWithItsReasonAndCounted) {
  const std::string ok_tail = " 1 0 0 0 0 0 0 1";
  struct Case {
    std::string bytes;
    DatagramError error;
  };
  const std::vector<Case> cases = {
      {"", DatagramError::kEmpty},
      {"convoy-mocap/1 b" + ok_tail + std::string(600, ' '), DatagramError::kTooLong},
      {"convoy-mocap/1 b\t1 0 0 0 0 0 0 1", DatagramError::kNotText},
      {std::string("convoy-mocap/1 b") + '\0' + ok_tail, DatagramError::kNotText},
      {"convoy-mocap/1 b" + ok_tail + "\n\n", DatagramError::kNotText},
      {"convoy-mocap/1 b\xc3\xa9" + ok_tail, DatagramError::kNotText},
      {"convoy-mocap/2 b" + ok_tail, DatagramError::kBadMagic},
      {"CONVOY-MOCAP/1 b" + ok_tail, DatagramError::kBadMagic},
      {"   ", DatagramError::kBadMagic},
      {"convoy-mocap/1 b 1 0 0 0 0 0 0", DatagramError::kFieldCount},
      {"convoy-mocap/1 b" + ok_tail + " 5", DatagramError::kFieldCount},
      {"convoy-mocap/1", DatagramError::kFieldCount},
      {"convoy-mocap/1 " + std::string(65, 'b') + ok_tail, DatagramError::kBadBodyName},
      {"convoy-mocap/1 rob-1" + ok_tail, DatagramError::kBadBodyName},
      {"convoy-mocap/1 b -1 0 0 0 0 0 0 1", DatagramError::kBadStamp},
      {"convoy-mocap/1 b 1.5 0 0 0 0 0 0 1", DatagramError::kBadStamp},
      {"convoy-mocap/1 b 99999999999999999999 0 0 0 0 0 0 1", DatagramError::kBadStamp},
      {"convoy-mocap/1 b 9223372036854775808 0 0 0 0 0 0 1", DatagramError::kBadStamp},
      {"convoy-mocap/1 b 1 0x10 0 0 0 0 0 1", DatagramError::kBadNumber},
      {"convoy-mocap/1 b 1 +1 0 0 0 0 0 1", DatagramError::kBadNumber},
      {"convoy-mocap/1 b 1 1,5 0 0 0 0 0 1", DatagramError::kBadNumber},
      {"convoy-mocap/1 b 1 0 0 0 0 0 0 one", DatagramError::kBadNumber},
      {"convoy-mocap/1 b 1 nan 0 0 0 0 0 1", DatagramError::kNotFinite},
      {"convoy-mocap/1 b 1 0 -inf 0 0 0 0 1", DatagramError::kNotFinite},
      {"convoy-mocap/1 b 1 0 0 1e999 0 0 0 1", DatagramError::kNotFinite},
  };
  DatagramCounts counts;
  for (const Case& c : cases) {
    Measurement m;
    const DatagramError error = ParseDatagram(c.bytes, m);
    EXPECT_EQ(error, c.error) << "\"" << c.bytes << "\": got " << ToString(error);
    EXPECT_NE(std::string(ToString(error)), "unknown");
    counts.Count(error);
  }
  counts.Count(DatagramError::kNone);
  EXPECT_EQ(counts.Refused(), cases.size());
  EXPECT_EQ(counts.Accepted(), 1u);
  for (std::size_t e = 1; e < kDatagramErrorKinds; ++e) {
    EXPECT_GE(counts.by_error[e], 1u) << "no case for " << ToString(static_cast<DatagramError>(e));
  }
}

TEST(Datagram, ExactlyTheLimitIsAcceptedOneMoreIsNot) {
  std::string at_limit = "convoy-mocap/1 b 1 0 0 0 0 0 0 1";
  at_limit.insert(at_limit.size() - 1, std::string(kMaxDatagramBytes - at_limit.size(), '0'));
  ASSERT_EQ(at_limit.size(), kMaxDatagramBytes);
  Measurement m;
  EXPECT_EQ(ParseDatagram(at_limit, m), DatagramError::kNone);
  EXPECT_EQ(ParseDatagram(at_limit + "\n", m), DatagramError::kTooLong);
}

// ---- the core ----

CoreConfig TwoBodies() {
  CoreConfig config;
  config.bodies = {{"r1", 1}, {"r2", 2}};
  return config;  // tilt 0.35, lost 100 ms, latency 100 ms
}

Measurement At(const std::string& body, std::int64_t stamp_ns, double x, double y, double yaw,
               double pitch = 0.0) {
  Measurement m;
  m.body = body;
  m.stamp_ns = stamp_ns;
  m.x_m = x;
  m.y_m = y;
  m.q = FromYawPitchRoll(yaw, pitch, 0.0);
  return m;
}

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;

TEST(MocapCore, KnownBodiesBecomeTheirRobotsPosesWithFrameCountersAndLatency) {
  MocapCore core(TwoBodies());
  const auto a = core.OnMeasurement(At("r1", kT0, 1.0, 2.0, 0.5), kT0 + 3 * kMs, 0);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->robot_id, 1);
  EXPECT_EQ(a->tick, 1u);
  EXPECT_EQ(a->stamp_ns, kT0);
  EXPECT_EQ(a->x_m, 1.0);
  EXPECT_EQ(a->y_m, 2.0);
  EXPECT_NEAR(a->theta_rad, 0.5, 1e-12);
  EXPECT_TRUE(a->valid);
  EXPECT_NEAR(a->latency_ms, 3.0, 1e-9);
  const auto b = core.OnMeasurement(At("r2", kT0, 0, 0, 0), kT0 + kMs, 0);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->robot_id, 2);
  EXPECT_EQ(b->tick, 1u);  // each robot its own counter
  const auto c = core.OnMeasurement(At("r1", kT0 + 5 * kMs, 1.0, 2.0, 0.5), kT0 + 6 * kMs, 0);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->tick, 2u);
  const LatencyStats latency = core.TakeLatency();
  EXPECT_EQ(latency.count, 3u);
  EXPECT_NEAR(latency.max_ms, 3.0, 1e-9);
  EXPECT_NEAR(latency.min_ms, 1.0, 1e-9);
  EXPECT_NEAR(latency.MeanMs(), 5.0 / 3.0, 1e-9);
  EXPECT_EQ(core.TakeLatency().count, 0u);
  EXPECT_EQ(core.counts().valid, 3u);
}

TEST(MocapCore, UnknownBodiesAndOldStampsPublishNothingAndAreCounted) {
  MocapCore core(TwoBodies());
  EXPECT_FALSE(core.OnMeasurement(At("r3", kT0, 0, 0, 0), kT0, 0));
  EXPECT_EQ(core.counts().unknown_body, 1u);
  ASSERT_TRUE(core.OnMeasurement(At("r1", kT0, 0, 0, 0), kT0, 0));
  EXPECT_FALSE(core.OnMeasurement(At("r1", kT0, 0, 0, 0), kT0, 0));      // duplicate
  EXPECT_FALSE(core.OnMeasurement(At("r1", kT0 - 1, 0, 0, 0), kT0, 0));  // reordered
  EXPECT_EQ(core.counts().not_newer, 2u);
  EXPECT_EQ(core.counts().measurements, 4u);
}

TEST(MocapCore, TiltedLateAheadAndBrokenMeasurementsGoOutInvalid) {
  MocapCore core(TwoBodies());
  const auto tilted = core.OnMeasurement(At("r1", kT0, 0, 0, 0, 0.36), kT0, 0);
  ASSERT_TRUE(tilted);
  EXPECT_FALSE(tilted->valid);
  EXPECT_EQ(tilted->verdict, Verdict::kTilted);
  const auto late = core.OnMeasurement(At("r1", kT0 + 1, 0, 0, 0), kT0 + 101 * kMs, 0);
  ASSERT_TRUE(late);
  EXPECT_EQ(late->verdict, Verdict::kLate);
  const auto fine = core.OnMeasurement(At("r1", kT0 + 2, 0, 0, 0), kT0 + 99 * kMs, 0);
  ASSERT_TRUE(fine);
  EXPECT_TRUE(fine->valid);
  const auto ahead = core.OnMeasurement(At("r1", kT0 + 200 * kMs, 0, 0, 0), kT0 + 99 * kMs, 0);
  ASSERT_TRUE(ahead);
  EXPECT_EQ(ahead->verdict, Verdict::kAhead);
  Measurement broken = At("r2", kT0, 0, 0, 0);
  broken.q = Quaternion{0, 0, 0, 0};
  const auto bad = core.OnMeasurement(broken, kT0, 0);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->verdict, Verdict::kBadQuaternion);
  EXPECT_FALSE(bad->valid);
  const CoreCounts& c = core.counts();
  EXPECT_EQ(c.tilted, 1u);
  EXPECT_EQ(c.late, 1u);
  EXPECT_EQ(c.ahead, 1u);
  EXPECT_EQ(c.bad_quaternion, 1u);
  EXPECT_EQ(c.valid, 1u);
}

TEST(MocapCore, ALostBodyGoesOutInvalidOncePerPeriodUntilItIsBack) {
  MocapCore core(TwoBodies());
  std::vector<PoseOut> lost;
  core.CheckLost(500 * kMs, lost);
  EXPECT_TRUE(lost.empty());  // never seen: nothing to say
  ASSERT_TRUE(core.OnMeasurement(At("r1", kT0, 3.0, 4.0, 1.0), kT0, 0));
  core.CheckLost(99 * kMs, lost);
  EXPECT_TRUE(lost.empty());
  core.CheckLost(100 * kMs, lost);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].robot_id, 1);
  EXPECT_FALSE(lost[0].valid);
  EXPECT_EQ(lost[0].verdict, Verdict::kLost);
  EXPECT_EQ(lost[0].tick, 2u);
  EXPECT_EQ(lost[0].stamp_ns, kT0);
  EXPECT_EQ(lost[0].x_m, 3.0);
  core.CheckLost(150 * kMs, lost);
  EXPECT_EQ(lost.size(), 1u);  // not again within the period
  core.CheckLost(200 * kMs, lost);
  EXPECT_EQ(lost.size(), 2u);
  const auto back =
      core.OnMeasurement(At("r1", kT0 + 300 * kMs, 3.0, 4.0, 1.0), kT0 + 300 * kMs, 210 * kMs);
  ASSERT_TRUE(back);
  EXPECT_TRUE(back->valid);
  EXPECT_EQ(back->tick, 4u);
  core.CheckLost(250 * kMs, lost);
  EXPECT_EQ(lost.size(), 2u);
  EXPECT_EQ(core.counts().lost, 2u);
}

TEST(MocapCore, ConfigIsValidatedOnce) {
  CoreConfig config = TwoBodies();
  config.bodies.push_back({"r1", 3});
  EXPECT_THROW(MocapCore{config}, std::invalid_argument);
  config = TwoBodies();
  config.bodies.push_back({"r3", 2});
  EXPECT_THROW(MocapCore{config}, std::invalid_argument);
  config = TwoBodies();
  config.max_tilt_rad = 0.0;
  EXPECT_THROW(MocapCore{config}, std::invalid_argument);
  EXPECT_THROW(MocapCore{CoreConfig{}}, std::invalid_argument);
}

}  // namespace
}  // namespace convoy::mocap
