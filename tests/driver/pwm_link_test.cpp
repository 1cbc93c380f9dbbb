// The two ends of a convoy-pwm/1 link against each other, bytes in between: the agent's torques
// reach the simulated board's wheels through Eq. 22 and its inverse (within half a PWM step);
// the driver's watchdog commands zero once torques stop; the board's own timeout stops the
// motors and says so until the next valid command; corrupt bytes are flagged once; feedback
// comes back in the board's units, saturated, never NaN.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "convoy/driver/pwm_link.hpp"

namespace convoy::driver {
namespace {

// Half a PWM step of Eq. 22, in N m: what quantisation may cost a torque.
const double kHalfStepNm = 0.5 / PwmMapping{}.gain_pwm_per_nm;

void Send(PwmHostLink& host, SimulatedPwmBoard& board, double now_ms) {
  board.Receive(pwm::Encode(host.NextCommand(now_ms)), now_ms);
}

TEST(PwmLink, TorquesReachTheWheelsWithinHalfAPwmStep) {
  PwmHostLink host(PwmMapping{}, 100.0);
  SimulatedPwmBoard board(PwmMapping{});
  for (const WheelTorques tau : {WheelTorques{0.5, -0.3, 1.2}, WheelTorques{-1.4, 0.9, 0.2}}) {
    host.SetTorques(tau, 0.0);
    Send(host, board, 1.0);
    const WheelTorques delivered = board.DeliveredTorquesNm(2.0);
    for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(delivered[i], tau[i], kHalfStepNm) << i;
  }
  EXPECT_EQ(board.commands_applied(), 2u);
  EXPECT_EQ(board.counts().Errors(), 0u);
}

TEST(PwmLink, ATinyTorqueDeliversAtMostHalfAStep) {
  PwmHostLink host(PwmMapping{}, 100.0);
  SimulatedPwmBoard board(PwmMapping{});
  host.SetTorques({0.0, 1e-4, -1e-4}, 0.0);
  Send(host, board, 0.0);
  // Eq. 22 sends a tiny torque as +-11 (the dead-zone offset); the board's wheel barely moves:
  // what is left above the dead zone is below half a step.
  const WheelTorques delivered = board.DeliveredTorquesNm(0.0);
  EXPECT_EQ(delivered[0], 0.0);
  EXPECT_LT(std::abs(delivered[1]), kHalfStepNm);
  EXPECT_LT(std::abs(delivered[2]), kHalfStepNm);
}

TEST(PwmLink, TheDriversWatchdogCommandsZeroOnceTorquesStop) {
  PwmHostLink host(PwmMapping{}, 100.0);
  EXPECT_TRUE(host.WatchdogTripped(0.0)) << "no torques yet";
  EXPECT_EQ(host.NextCommand(0.0).pwm, (std::array<std::int16_t, 3>{0, 0, 0}));
  host.SetTorques({1.0, 1.0, 1.0}, 10.0);
  EXPECT_FALSE(host.WatchdogTripped(110.0));
  EXPECT_NE(host.NextCommand(110.0).pwm[0], 0);
  EXPECT_TRUE(host.WatchdogTripped(110.5));
  EXPECT_EQ(host.NextCommand(110.5).pwm, (std::array<std::int16_t, 3>{0, 0, 0}));
  EXPECT_EQ(host.watchdog_zero_commands(), 2u);
  host.SetTorques({1.0, 1.0, 1.0}, 200.0);  // the agent is back
  EXPECT_NE(host.NextCommand(201.0).pwm[0], 0);
}

TEST(PwmLink, TheBoardStopsItsMotorsAfterItsTimeoutAndSaysSo) {
  PwmHostLink host(PwmMapping{}, 1e6);  // a host that would never stop on its own
  SimulatedPwmBoard board(PwmMapping{});
  host.SetTorques({1.0, -1.0, 0.5}, 0.0);
  Send(host, board, 0.0);
  EXPECT_NE(board.DeliveredTorquesNm(pwm::kBoardTimeoutMs)[0], 0.0);
  EXPECT_EQ(board.MakeFeedback({}, 12.0, pwm::kBoardTimeoutMs).faults & pwm::kFaultTimeout, 0);
  const double late_ms = pwm::kBoardTimeoutMs + 0.5;
  EXPECT_EQ(board.DeliveredTorquesNm(late_ms), (WheelTorques{0.0, 0.0, 0.0}));
  EXPECT_NE(board.MakeFeedback({}, 12.0, late_ms).faults & pwm::kFaultTimeout, 0);
  Send(host, board, 150.0);  // the next valid command clears it
  EXPECT_NE(board.DeliveredTorquesNm(150.0)[0], 0.0);
  EXPECT_EQ(board.MakeFeedback({}, 12.0, 150.0).faults & pwm::kFaultTimeout, 0);
}

TEST(PwmLink, CorruptBytesAreFlaggedInTheNextFeedbackOnly) {
  PwmHostLink host(PwmMapping{}, 100.0);
  SimulatedPwmBoard board(PwmMapping{});
  host.SetTorques({0.3, 0.3, 0.3}, 0.0);
  std::vector<std::uint8_t> bytes = pwm::Encode(host.NextCommand(0.0));
  bytes[5] ^= 0x40;  // a flipped bit: bad CRC
  board.Receive(bytes, 0.0);
  EXPECT_EQ(board.commands_applied(), 0u);
  EXPECT_EQ(board.counts().bad_crc, 1u);
  EXPECT_NE(board.MakeFeedback({}, 12.0, 1.0).faults & pwm::kFaultBadFrame, 0);
  EXPECT_EQ(board.MakeFeedback({}, 12.0, 2.0).faults & pwm::kFaultBadFrame, 0);
}

TEST(PwmLink, FeedbackComesBackInTheBoardsUnitsSaturatedAndNeverNan) {
  PwmHostLink host(PwmMapping{}, 100.0);
  SimulatedPwmBoard board(PwmMapping{});
  host.SetTorques({0.3, 0.3, 0.3}, 0.0);
  Send(host, board, 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::uint8_t> line = pwm::Encode(board.MakeFeedback({1.2345, -100.0, nan}, 11.1, 1));
  line.insert(line.begin(), {0x00, 0x13});  // line noise before it
  const std::vector<pwm::Feedback> got = host.Receive(line);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].wheel_speed_mrad_s[0], 1235);
  EXPECT_EQ(got[0].wheel_speed_mrad_s[1], -32768);  // -100 rad/s saturates the int16
  EXPECT_EQ(got[0].wheel_speed_mrad_s[2], 0);
  EXPECT_EQ(got[0].supply_mv, 11100);
  EXPECT_EQ(got[0].applied_sequence, 0);
  EXPECT_EQ(host.counts().garbage_bytes, 2u);
}

TEST(PwmLink, TheBoardClampsAHostsPwmToItsOwnRange) {
  PwmMapping wide;
  wide.max_pwm = 1000;
  PwmHostLink host(wide, 100.0);
  SimulatedPwmBoard board(PwmMapping{});  // +-255
  host.SetTorques({5.0, -5.0, 0.0}, 0.0);
  Send(host, board, 0.0);
  EXPECT_EQ(board.pwm()[0], 255);
  EXPECT_EQ(board.pwm()[1], -255);
}

TEST(PwmLink, ABadTimeoutOrMappingIsRefusedByName) {
  EXPECT_THROW(PwmHostLink(PwmMapping{}, 0.0), std::invalid_argument);
  PwmMapping bad;
  bad.gain_pwm_per_nm = -1.0;
  EXPECT_THROW(SimulatedPwmBoard{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace convoy::driver
