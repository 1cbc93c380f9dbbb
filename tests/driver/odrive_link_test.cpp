// The two ends of a robot's ODrive lines (odrive_link.hpp) wired to each other in memory: the
// host's lines go to the boards, the boards' replies back. Times are passed in.
#include "convoy/driver/odrive_link.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

namespace convoy::driver::odrive {
namespace {

std::vector<std::uint8_t> Bytes(const std::string& text) { return {text.begin(), text.end()}; }

// A robot's two boards and the host, talking at now_ms; returns the feedback replies received.
struct Robot {
  OdriveHostLink host{100.0};
  std::array<SimulatedOdriveBoard, kBoards> boards;

  int Exchange(double now_ms) {
    int feedback = 0;
    for (int b = 0; b < kBoards; ++b) {
      const std::string replies =
          boards[static_cast<std::size_t>(b)].Receive(Bytes(host.NextCommand(b, now_ms)), now_ms);
      feedback += host.Receive(b, Bytes(replies));
    }
    return feedback;
  }
  std::array<double, 3> Delivered(double now_ms) {
    std::array<double, 3> tau{};
    for (int w = 0; w < 3; ++w) {
      const WheelAxis at = WheelOf(w);
      tau[static_cast<std::size_t>(w)] =
          boards[static_cast<std::size_t>(at.board)].DeliveredTorqueNm(at.axis, now_ms);
    }
    return tau;
  }
};

TEST(OdriveLink, WheelsOneAndTwoOnTheFirstBoardWheelThreeOnTheSecond) {
  EXPECT_EQ(WheelOf(0).board, 0);
  EXPECT_EQ(WheelOf(0).axis, 0);
  EXPECT_EQ(WheelOf(1).board, 0);
  EXPECT_EQ(WheelOf(1).axis, 1);
  EXPECT_EQ(WheelOf(2).board, 1);
  EXPECT_EQ(WheelOf(2).axis, 0);
  EXPECT_EQ(AxesOn(0), 2);
  EXPECT_EQ(AxesOn(1), 1);
  EXPECT_THROW(WheelOf(3), std::out_of_range);
}

TEST(OdriveLink, TheAgentsTorquesReachTheWheelsAndTheSpeedsComeBack) {
  Robot robot;
  const WheelTorques tau_nm{0.5, -1.25, 0.03125};
  robot.host.SetTorques(tau_nm, 0.0);
  // The first exchange arms every axis in torque control: the set-points act at once.
  EXPECT_EQ(robot.Exchange(1.0), 3);
  EXPECT_TRUE(robot.boards[0].closed_loop(0));
  EXPECT_TRUE(robot.boards[0].closed_loop(1));
  EXPECT_TRUE(robot.boards[1].closed_loop(0));
  EXPECT_FALSE(robot.boards[1].closed_loop(1));  // no wheel on it: never armed
  const std::array<double, 3> delivered = robot.Delivered(1.0);
  for (std::size_t w = 0; w < 3; ++w) EXPECT_NEAR(delivered[w], tau_nm[w], 1e-6) << w;

  robot.boards[0].SetAxisState(1, 3.0, -1.5);  // wheel 2: 1.5 turns/s backwards
  robot.boards[1].SetAxisState(0, 0.0, 0.25);  // wheel 3
  robot.boards[0].SetVbus(11.5);
  robot.boards[1].SetVbus(12.25);
  EXPECT_EQ(robot.Exchange(10.0), 3);  // the speeds with every command
  EXPECT_NEAR(robot.host.wheel_speed_rad_s()[1], -1.5 * 2.0 * std::numbers::pi, 1e-5);
  EXPECT_NEAR(robot.host.wheel_speed_rad_s()[2], 0.25 * 2.0 * std::numbers::pi, 1e-5);
  EXPECT_DOUBLE_EQ(robot.host.supply_v(), 12.0);  // the supply every kRearmPeriodMs
  EXPECT_EQ(robot.Exchange(1.0 + kRearmPeriodMs), 3);
  EXPECT_DOUBLE_EQ(robot.host.supply_v(), 11.5);  // the lower of the two
  EXPECT_EQ(robot.host.counts().Errors(), 0u);
  EXPECT_EQ(robot.boards[0].counts().refused, 0u);
}

TEST(OdriveLink, TheDriversWatchdogCommandsZeroAndTheBoardsWatchdogDisarms) {
  Robot robot;
  robot.host.SetTorques({1.0, 1.0, 1.0}, 0.0);
  robot.Exchange(0.0);
  // The agent falls silent: after the torque timeout the driver commands zero.
  robot.Exchange(101.0);
  EXPECT_TRUE(robot.host.WatchdogTripped(101.0));
  EXPECT_EQ(robot.Delivered(101.0), (std::array<double, 3>{0.0, 0.0, 0.0}));
  // The driver falls silent: each axis disarms once its watchdog expires ...
  EXPECT_EQ(robot.Delivered(101.0 + kWatchdogMs + 1.0), (std::array<double, 3>{0.0, 0.0, 0.0}));
  EXPECT_FALSE(robot.boards[0].closed_loop(0));
  EXPECT_EQ(robot.boards[0].counts().watchdog_trips + robot.boards[1].counts().watchdog_trips, 3u);
  // ... and a set-point does not move it until the driver re-arms it (every kRearmPeriodMs).
  robot.host.SetTorques({1.0, 1.0, 1.0}, 210.0);
  robot.Exchange(210.0);
  EXPECT_EQ(robot.Delivered(210.0), (std::array<double, 3>{0.0, 0.0, 0.0}));
  robot.host.SetTorques({1.0, 1.0, 1.0}, kRearmPeriodMs);
  robot.Exchange(kRearmPeriodMs);
  EXPECT_EQ(robot.Delivered(kRearmPeriodMs), (std::array<double, 3>{1.0, 1.0, 1.0}));
}

TEST(OdriveLink, OneBatchOfRequestsAtATimeAndLostRepliesAreCounted) {
  OdriveHostLink host(100.0);
  host.SetTorques({0.1, 0.2, 0.3}, 0.0);
  const std::string first = host.NextCommand(0, 0.0);
  EXPECT_NE(first.find("f 0\n"), std::string::npos);
  EXPECT_NE(first.find("f 1\n"), std::string::npos);
  EXPECT_NE(first.find("r vbus_voltage\n"), std::string::npos);
  // Unanswered: the next command carries torques only ...
  const std::string second = host.NextCommand(0, 20.0);
  EXPECT_NE(second.find("c 0 0.1"), std::string::npos);
  EXPECT_EQ(second.find("f 0"), std::string::npos);
  // ... until the batch is declared lost.
  const std::string third = host.NextCommand(0, 20.0 + kReplyTimeoutMs);
  EXPECT_NE(third.find("f 0\n"), std::string::npos);
  EXPECT_EQ(host.counts().lost_replies, 3u);
  // A reply of the wrong shape (a supply value where a feedback reply is due) drops the batch.
  EXPECT_EQ(host.Receive(0, Bytes("12.0\n")), 0);
  EXPECT_EQ(host.counts().bad_replies, 1u);
  EXPECT_EQ(host.Receive(0, Bytes("1.0 2.0\n")), 0);  // nothing outstanding any more
  EXPECT_EQ(host.counts().unexpected, 1u);
}

TEST(OdriveLink, TheBoardRefusesJunkAndUnknownPropertiesAndAppliesNothingFromThem) {
  SimulatedOdriveBoard board;
  EXPECT_EQ(
      board.Receive(Bytes("w axis0.requested_state 8\nw axis0.controller.config.control_mode 1\n"
                          "c 0 nan\nc 2 1.0\nx\nr no_such_thing\n"),
                    0.0),
      "invalid property\n");
  EXPECT_EQ(board.counts().refused, 4u);
  EXPECT_EQ(board.counts().torque_commands, 0u);
  EXPECT_EQ(board.DeliveredTorqueNm(0, 1.0), 0.0);
  // Position control (an ODrive's default) delivers no torque set-point.
  SimulatedOdriveBoard position;
  position.Receive(Bytes("w axis0.requested_state 8\nc 0 1.0\n"), 0.0);
  EXPECT_EQ(position.DeliveredTorqueNm(0, 1.0), 0.0);
}

}  // namespace
}  // namespace convoy::driver::odrive
