#pragma once
// The two ends of the ODrive ASCII lines of one robot (odrive_ascii.hpp), as pure state
// machines: the host end that convoy-driver runs, and the board end that the plant's simulated
// ODrive runs. A three-wheel robot takes two boards: wheels 1 and 2 on board 0's axes 0 and 1,
// wheel 3 on board 1's axis 0 (WheelOf). Times are passed in, in milliseconds of any monotonic
// clock: no I/O, no clock here.
//
// Host end (OdriveHostLink), per board and line:
//   - on opening the line, and every kRearmPeriodMs after: torque control mode and closed loop
//     for each axis it drives ("w axisN.controller.config.control_mode 1",
//     "w axisN.requested_state 8"): a board whose watchdog tripped is idle until re-armed;
//   - every command: "c <axis> <torque_nm>" for each axis (which feeds the axis watchdog); zero
//     torque once the agent's torques are older than the torque timeout (the driver-side
//     watchdog);
//   - one batch of requests at a time: "f <axis>" for each axis (and "r vbus_voltage" every
//     kRearmPeriodMs) goes out with a command only when the previous batch is answered, or
//     unanswered for kReplyTimeoutMs (its replies are then counted lost). Replies carry no
//     request id, so they are matched in order; a reply of the wrong shape (a feedback reply
//     has two numbers, the supply one) is counted and the batch dropped.
// Board end (SimulatedOdriveBoard), per board: each axis delivers its torque set-point while it
// is in closed loop, in torque control, and fed within kWatchdogMs; on a watchdog timeout it
// goes idle (an ODrive disarms) until closed loop is requested again.
#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "convoy/driver/odrive_ascii.hpp"

namespace convoy::driver::odrive {

inline constexpr int kBoards = 2;             // a three-wheel robot
inline constexpr double kWatchdogMs = 100.0;  // the boards' axis watchdog (config.watchdog_timeout)
inline constexpr double kRearmPeriodMs = 500.0;   // host: re-arm and supply read period
inline constexpr double kReplyTimeoutMs = 100.0;  // host: a batch unanswered this long is lost
inline constexpr int kClosedLoopState = 8;        // AXIS_STATE_CLOSED_LOOP_CONTROL
inline constexpr int kIdleState = 1;              // AXIS_STATE_IDLE
inline constexpr int kTorqueControlMode = 1;      // CONTROL_MODE_TORQUE_CONTROL

struct WheelAxis {
  int board = 0;
  int axis = 0;
};
// Wheel w (0..2) -> its board and axis.
WheelAxis WheelOf(int wheel);
// How many axes board b drives (2, then 1).
int AxesOn(int board);

using WheelTorques = std::array<double, 3>;  // tau_1..3 in N m

struct HostCounts {
  std::uint64_t replies = 0;       // replies matched to a request
  std::uint64_t bad_replies = 0;   // a reply that was not the expected numbers
  std::uint64_t unexpected = 0;    // a line with no request outstanding
  std::uint64_t lost_replies = 0;  // requests unanswered within kReplyTimeoutMs
  std::uint64_t Errors() const { return bad_replies + unexpected + lost_replies; }
};

class OdriveHostLink {
 public:
  // Throws std::invalid_argument for a timeout that is not > 0.
  explicit OdriveHostLink(double torque_timeout_ms);

  void SetTorques(const WheelTorques& tau_nm, double now_ms);
  bool WatchdogTripped(double now_ms) const;
  // Board b's line was (re)opened: its queue is cleared and it is armed on the next command.
  void Opened(int board);
  // The lines to write to board b now: arming when due, its axes' torques (zero once the
  // watchdog tripped), and the next batch of requests when the last one is done.
  std::string NextCommand(int board, double now_ms);
  // Bytes read from board b; returns the number of wheel feedback replies they completed.
  int Receive(int board, std::span<const std::uint8_t> bytes);

  // The latest feedback: wheel speeds (rad/s) and the lowest supply of the boards (V).
  const std::array<double, 3>& wheel_speed_rad_s() const { return wheel_speed_rad_s_; }
  double supply_v() const { return supply_v_; }
  const HostCounts& counts() const { return counts_; }
  const LineCounts& line_counts(int board) const { return decoders_.at(board).counts(); }
  std::uint64_t watchdog_zero_commands() const { return watchdog_zero_commands_; }

 private:
  enum class Pending { kFeedbackAxis0, kFeedbackAxis1, kVbus };
  struct Board {
    std::deque<Pending> pending;           // the batch outstanding, in order
    double requested_at_ms = 0.0;          // when it went out
    std::optional<double> armed_at_ms;     // none: arm on the next command
    std::optional<double> supply_read_ms;  // none: read the supply with the next batch
  };

  double torque_timeout_ms_;
  std::optional<double> torques_at_ms_;
  WheelTorques tau_nm_{};
  std::array<Board, kBoards> boards_;
  std::array<LineDecoder, kBoards> decoders_;
  std::array<double, 3> wheel_speed_rad_s_{};
  std::array<double, kBoards> board_vbus_v_{};
  double supply_v_ = 0.0;
  HostCounts counts_;
  std::uint64_t watchdog_zero_commands_ = 0;
};

struct BoardCounts {
  std::uint64_t torque_commands = 0;  // valid 'c' lines
  std::uint64_t refused = 0;          // lines refused (ParseRequest), or an unknown property
  std::uint64_t watchdog_trips = 0;   // axes disarmed by their watchdog
};

class SimulatedOdriveBoard {
 public:
  SimulatedOdriveBoard() = default;

  // Bytes from the host at now_ms; returns the replies to write back, in order.
  std::string Receive(std::span<const std::uint8_t> bytes, double now_ms);
  // What the axis's motor delivers at now_ms (N m): its set-point while closed loop, torque
  // mode and fed; zero otherwise. Disarms the axis when its watchdog expired.
  double DeliveredTorqueNm(int axis, double now_ms);
  // The simulated wheel's state, for the feedback replies.
  void SetAxisState(int axis, double pos_turns, double vel_turns_s);
  void SetVbus(double vbus_v) { vbus_v_ = vbus_v; }

  bool closed_loop(int axis) const { return axes_.at(axis).state == kClosedLoopState; }
  const BoardCounts& counts() const { return counts_; }
  const LineCounts& line_counts() const { return decoder_.counts(); }

 private:
  struct Axis {
    int state = kIdleState;
    int control_mode = 3;  // CONTROL_MODE_POSITION_CONTROL, an ODrive's default
    double torque_setpoint_nm = 0.0;
    std::optional<double> fed_at_ms;
    double pos_turns = 0.0;
    double vel_turns_s = 0.0;
  };
  void Expire(Axis& axis, double now_ms);
  std::string Apply(const Request& request, double now_ms);

  std::array<Axis, kAxesPerBoard> axes_;
  LineDecoder decoder_;
  double vbus_v_ = 12.0;
  BoardCounts counts_;
};

}  // namespace convoy::driver::odrive
