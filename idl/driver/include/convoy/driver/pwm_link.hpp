#pragma once
// The two ends of a convoy-pwm/1 serial link (pwm_frame.hpp), as pure state machines: the host
// end that convoy-driver runs, and the board end that the simulated board runs. Times are
// passed in, in milliseconds of any monotonic clock: no I/O, no clock here.
//
// Host end (PwmHostLink): the agent's latest wheel torques become a command frame (Eq. 22,
// PwmMapping), and a zero command once the latest torques are older than the driver's torque
// timeout (the driver-side watchdog: an agent that stopped answering never leaves the wheels
// driven). The board's bytes become feedback frames, counted.
//
// Board end (SimulatedPwmBoard): each valid command sets the wheels' PWM; the motors deliver
// PwmToTorque of it (the inverse of Eq. 22: dead zone and PWM quantisation included), and
// nothing once no valid command arrived for kBoardTimeoutMs (the board-side watchdog, reported
// in the feedback's fault flags until the next valid command).
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "convoy/driver/pwm_frame.hpp"
#include "convoy/driver/pwm_mapping.hpp"

namespace convoy::driver {

using WheelTorques = std::array<double, 3>;  // tau_1..3 in N m

class PwmHostLink {
 public:
  // Throws std::invalid_argument for a bad mapping or a timeout that is not > 0.
  PwmHostLink(PwmMapping mapping, double torque_timeout_ms);

  // The agent's torques, received at now_ms.
  void SetTorques(const WheelTorques& tau_nm, double now_ms);
  // True when no torques arrived within the timeout (or none ever).
  bool WatchdogTripped(double now_ms) const;
  // The next command: the latest torques through Eq. 22, or zero PWM when the watchdog tripped.
  pwm::Command NextCommand(double now_ms);
  // Bytes read from the board; returns the feedback frames they completed.
  std::vector<pwm::Feedback> Receive(std::span<const std::uint8_t> bytes);
  // The line was quiet for longer than a frame takes (see FrameDecoder::Silence).
  void Silence() { decoder_.Silence(); }

  const pwm::DecoderCounts& counts() const { return decoder_.counts(); }
  std::uint64_t watchdog_zero_commands() const { return watchdog_zero_commands_; }

 private:
  PwmMapping mapping_;
  double torque_timeout_ms_;
  std::optional<double> torques_at_ms_;
  WheelTorques tau_nm_{};
  std::uint8_t sequence_ = 0;
  std::uint64_t watchdog_zero_commands_ = 0;
  pwm::FrameDecoder decoder_{pwm::kTypeFeedback};
};

class SimulatedPwmBoard {
 public:
  explicit SimulatedPwmBoard(PwmMapping mapping);

  // Bytes from the host at now_ms: every valid command sets the wheels' PWM.
  void Receive(std::span<const std::uint8_t> bytes, double now_ms);
  void Silence() { decoder_.Silence(); }
  // True when no valid command arrived within kBoardTimeoutMs (or none ever): motors stopped.
  bool TimedOut(double now_ms) const;
  // What the motors deliver at now_ms: PwmToTorque of the latest command, zero once timed out.
  WheelTorques DeliveredTorquesNm(double now_ms) const;
  // The board's reply: wheel speeds (rad/s, sent in mrad/s, saturated to int16), supply, faults
  // (timeout, and a corrupt frame since the last feedback), the last applied sequence number.
  pwm::Feedback MakeFeedback(const std::array<double, 3>& wheel_speed_rad_s, double supply_v,
                             double now_ms);

  const std::array<std::int16_t, 3>& pwm() const { return pwm_; }
  const pwm::DecoderCounts& counts() const { return decoder_.counts(); }
  std::uint64_t commands_applied() const { return commands_applied_; }

 private:
  PwmMapping mapping_;
  pwm::FrameDecoder decoder_{pwm::kTypeCommand};
  std::optional<double> command_at_ms_;
  std::array<std::int16_t, 3> pwm_{};
  std::uint8_t applied_sequence_ = 0;
  std::uint8_t feedback_sequence_ = 0;
  std::uint64_t commands_applied_ = 0;
  std::uint64_t errors_reported_ = 0;  // decoder errors already flagged in a feedback
};

}  // namespace convoy::driver
