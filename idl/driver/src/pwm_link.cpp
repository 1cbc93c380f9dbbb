#include "convoy/driver/pwm_link.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace convoy::driver {

PwmHostLink::PwmHostLink(PwmMapping mapping, double torque_timeout_ms)
    : mapping_(mapping), torque_timeout_ms_(torque_timeout_ms) {
  mapping_.Validate();
  if (!(torque_timeout_ms > 0.0) || !std::isfinite(torque_timeout_ms)) {
    throw std::invalid_argument("torque_timeout_ms: expected > 0, got " +
                                std::to_string(torque_timeout_ms));
  }
}

void PwmHostLink::SetTorques(const WheelTorques& tau_nm, double now_ms) {
  tau_nm_ = tau_nm;
  torques_at_ms_ = now_ms;
}

bool PwmHostLink::WatchdogTripped(double now_ms) const {
  return !torques_at_ms_ || now_ms - *torques_at_ms_ > torque_timeout_ms_;
}

pwm::Command PwmHostLink::NextCommand(double now_ms) {
  pwm::Command command;
  command.sequence = sequence_++;
  if (WatchdogTripped(now_ms)) {
    ++watchdog_zero_commands_;
    return command;  // zero PWM
  }
  for (std::size_t i = 0; i < 3; ++i) {
    command.pwm[i] = static_cast<std::int16_t>(TorqueToPwm(mapping_, tau_nm_[i]));
  }
  return command;
}

std::vector<pwm::Feedback> PwmHostLink::Receive(std::span<const std::uint8_t> bytes) {
  std::vector<pwm::Feedback> out;
  for (const pwm::FrameDecoder::Frame& frame : decoder_.Feed(bytes)) {
    if (const std::optional<pwm::Feedback> feedback = pwm::ParseFeedback(frame)) {
      out.push_back(*feedback);
    }
  }
  return out;
}

SimulatedPwmBoard::SimulatedPwmBoard(PwmMapping mapping) : mapping_(mapping) {
  mapping_.Validate();
}

void SimulatedPwmBoard::Receive(std::span<const std::uint8_t> bytes, double now_ms) {
  for (const pwm::FrameDecoder::Frame& frame : decoder_.Feed(bytes)) {
    const std::optional<pwm::Command> command = pwm::ParseCommand(frame);
    if (!command) continue;
    for (std::size_t i = 0; i < 3; ++i) {
      // A board clamps to its own range whatever the host sends.
      pwm_[i] = static_cast<std::int16_t>(
          std::clamp<int>(command->pwm[i], -mapping_.max_pwm, mapping_.max_pwm));
    }
    applied_sequence_ = command->sequence;
    command_at_ms_ = now_ms;
    ++commands_applied_;
  }
}

bool SimulatedPwmBoard::TimedOut(double now_ms) const {
  return !command_at_ms_ || now_ms - *command_at_ms_ > pwm::kBoardTimeoutMs;
}

WheelTorques SimulatedPwmBoard::DeliveredTorquesNm(double now_ms) const {
  WheelTorques tau{};
  if (TimedOut(now_ms)) return tau;
  for (std::size_t i = 0; i < 3; ++i) tau[i] = PwmToTorque(mapping_, pwm_[i]);
  return tau;
}

pwm::Feedback SimulatedPwmBoard::MakeFeedback(const std::array<double, 3>& wheel_speed_rad_s,
                                              double supply_v, double now_ms) {
  pwm::Feedback feedback;
  feedback.sequence = feedback_sequence_++;
  for (std::size_t i = 0; i < 3; ++i) {
    const double mrad_s = std::isfinite(wheel_speed_rad_s[i]) ? wheel_speed_rad_s[i] * 1e3 : 0.0;
    feedback.wheel_speed_mrad_s[i] = static_cast<std::int16_t>(std::lround(
        std::clamp(mrad_s, static_cast<double>(INT16_MIN), static_cast<double>(INT16_MAX))));
  }
  const double mv = std::isfinite(supply_v) ? supply_v * 1e3 : 0.0;
  feedback.supply_mv = static_cast<std::uint16_t>(std::lround(std::clamp(mv, 0.0, 65535.0)));
  if (TimedOut(now_ms)) feedback.faults |= pwm::kFaultTimeout;
  if (decoder_.counts().Errors() > errors_reported_) {
    feedback.faults |= pwm::kFaultBadFrame;
    errors_reported_ = decoder_.counts().Errors();
  }
  feedback.applied_sequence = applied_sequence_;
  return feedback;
}

}  // namespace convoy::driver
