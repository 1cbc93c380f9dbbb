#include "convoy/driver/odrive_link.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <variant>

namespace convoy::driver::odrive {
namespace {

constexpr double kTurn = 2.0 * std::numbers::pi;  // rad per turn

std::string AxisProperty(int axis, const char* property) {
  return "axis" + std::to_string(axis) + "." + property;
}

}  // namespace

WheelAxis WheelOf(int wheel) {
  if (wheel < 0 || wheel > 2) throw std::out_of_range("odrive: wheel " + std::to_string(wheel));
  return wheel < 2 ? WheelAxis{0, wheel} : WheelAxis{1, 0};
}

int AxesOn(int board) { return board == 0 ? 2 : 1; }

// ---------------------------------------------------------------------------------------------
// Host end

OdriveHostLink::OdriveHostLink(double torque_timeout_ms) : torque_timeout_ms_(torque_timeout_ms) {
  if (!(torque_timeout_ms > 0.0) || !std::isfinite(torque_timeout_ms)) {
    throw std::invalid_argument("torque_timeout_ms: expected > 0, got " +
                                std::to_string(torque_timeout_ms));
  }
}

void OdriveHostLink::SetTorques(const WheelTorques& tau_nm, double now_ms) {
  tau_nm_ = tau_nm;
  torques_at_ms_ = now_ms;
}

bool OdriveHostLink::WatchdogTripped(double now_ms) const {
  return !torques_at_ms_ || now_ms - *torques_at_ms_ > torque_timeout_ms_;
}

void OdriveHostLink::Opened(int board) {
  Board& b = boards_.at(board);
  b.pending.clear();
  b.armed_at_ms.reset();
  decoders_.at(board) = LineDecoder();
}

std::string OdriveHostLink::NextCommand(int board, double now_ms) {
  Board& b = boards_.at(board);
  std::string lines;
  const bool tripped = WatchdogTripped(now_ms);
  if (tripped) ++watchdog_zero_commands_;
  if (!b.armed_at_ms || now_ms - *b.armed_at_ms >= kRearmPeriodMs) {
    b.armed_at_ms = now_ms;
    for (int axis = 0; axis < AxesOn(board); ++axis) {
      lines += WriteProperty(AxisProperty(axis, "controller.config.control_mode"),
                             std::to_string(kTorqueControlMode));
      lines +=
          WriteProperty(AxisProperty(axis, "requested_state"), std::to_string(kClosedLoopState));
    }
  }
  for (int axis = 0; axis < AxesOn(board); ++axis) {
    const int wheel = board == 0 ? axis : 2;
    lines += TorqueCommand(axis, tripped ? 0.0 : tau_nm_[static_cast<std::size_t>(wheel)]);
  }
  if (!b.pending.empty()) {
    if (now_ms - b.requested_at_ms < kReplyTimeoutMs) return lines;  // still being answered
    counts_.lost_replies += b.pending.size();
    b.pending.clear();
  }
  for (int axis = 0; axis < AxesOn(board); ++axis) {
    lines += FeedbackRequest(axis);
    b.pending.push_back(axis == 0 ? Pending::kFeedbackAxis0 : Pending::kFeedbackAxis1);
  }
  if (!b.supply_read_ms || now_ms - *b.supply_read_ms >= kRearmPeriodMs) {
    b.supply_read_ms = now_ms;
    lines += ReadProperty("vbus_voltage");
    b.pending.push_back(Pending::kVbus);
  }
  b.requested_at_ms = now_ms;
  return lines;
}

int OdriveHostLink::Receive(int board, std::span<const std::uint8_t> bytes) {
  Board& b = boards_.at(board);
  int feedback = 0;
  for (const std::string& line : decoders_.at(board).Feed(bytes)) {
    if (b.pending.empty()) {
      ++counts_.unexpected;
      continue;
    }
    const Pending expected = b.pending.front();
    b.pending.pop_front();
    if (expected == Pending::kVbus) {
      const std::optional<double> vbus = ParseNumberReply(line);
      if (!vbus) {  // out of step with the requests: drop the batch, the next one resyncs
        ++counts_.bad_replies;
        b.pending.clear();
        continue;
      }
      board_vbus_v_[static_cast<std::size_t>(board)] = *vbus;
      supply_v_ = *vbus;  // the lowest of the boards that reported
      for (const double v : board_vbus_v_) {
        if (v > 0.0) supply_v_ = std::min(supply_v_, v);
      }
      ++counts_.replies;
      continue;
    }
    const std::optional<FeedbackReply> reply = ParseFeedbackReply(line);
    if (!reply) {
      ++counts_.bad_replies;
      b.pending.clear();
      continue;
    }
    const int axis = expected == Pending::kFeedbackAxis0 ? 0 : 1;
    const int wheel = board == 0 ? axis : 2;
    wheel_speed_rad_s_[static_cast<std::size_t>(wheel)] = reply->vel_turns_s * kTurn;
    ++counts_.replies;
    ++feedback;
  }
  return feedback;
}

// ---------------------------------------------------------------------------------------------
// Board end

void SimulatedOdriveBoard::Expire(Axis& axis, double now_ms) {
  if (axis.state == kClosedLoopState &&
      (!axis.fed_at_ms || now_ms - *axis.fed_at_ms > kWatchdogMs)) {
    axis.state = kIdleState;  // an ODrive's watchdog disarms the axis
    ++counts_.watchdog_trips;
  }
}

std::string SimulatedOdriveBoard::Apply(const Request& request, double now_ms) {
  char text[96];
  if (const auto* c = std::get_if<SetTorque>(&request)) {
    Axis& axis = axes_[static_cast<std::size_t>(c->axis)];
    Expire(axis, now_ms);
    axis.torque_setpoint_nm = c->torque_nm;
    axis.fed_at_ms = now_ms;
    ++counts_.torque_commands;
    return "";
  }
  if (const auto* f = std::get_if<AskFeedback>(&request)) {
    const Axis& axis = axes_[static_cast<std::size_t>(f->axis)];
    std::snprintf(text, sizeof text, "%.6f %.6f\n", axis.pos_turns, axis.vel_turns_s);
    return text;
  }
  if (const auto* u = std::get_if<FeedWatchdog>(&request)) {
    Axis& axis = axes_[static_cast<std::size_t>(u->axis)];
    Expire(axis, now_ms);
    axis.fed_at_ms = now_ms;
    return "";
  }
  if (const auto* r = std::get_if<Read>(&request)) {
    if (r->property == "vbus_voltage") {
      std::snprintf(text, sizeof text, "%.3f\n", vbus_v_);
      return text;
    }
    ++counts_.refused;
    return "invalid property\n";  // as an ODrive answers
  }
  const auto& w = std::get<Write>(request);
  for (int a = 0; a < kAxesPerBoard; ++a) {
    Axis& axis = axes_[static_cast<std::size_t>(a)];
    if (w.property == AxisProperty(a, "requested_state")) {
      if (w.value == std::to_string(kClosedLoopState)) {
        axis.state = kClosedLoopState;
        axis.fed_at_ms = now_ms;  // arming starts the watchdog afresh
      } else if (w.value == std::to_string(kIdleState)) {
        axis.state = kIdleState;
      } else {
        ++counts_.refused;
      }
      return "";
    }
    if (w.property == AxisProperty(a, "controller.config.control_mode")) {
      axis.control_mode = std::atoi(w.value.c_str());
      return "";
    }
  }
  ++counts_.refused;
  return "";
}

std::string SimulatedOdriveBoard::Receive(std::span<const std::uint8_t> bytes, double now_ms) {
  std::string replies;
  for (const std::string& line : decoder_.Feed(bytes)) {
    std::string why;
    const std::optional<Request> request = ParseRequest(line, &why);
    if (!request) {
      ++counts_.refused;
      continue;
    }
    replies += Apply(*request, now_ms);
  }
  return replies;
}

double SimulatedOdriveBoard::DeliveredTorqueNm(int axis_index, double now_ms) {
  Axis& axis = axes_.at(static_cast<std::size_t>(axis_index));
  Expire(axis, now_ms);
  if (axis.state != kClosedLoopState || axis.control_mode != kTorqueControlMode) return 0.0;
  return axis.torque_setpoint_nm;
}

void SimulatedOdriveBoard::SetAxisState(int axis, double pos_turns, double vel_turns_s) {
  axes_.at(static_cast<std::size_t>(axis)).pos_turns = pos_turns;
  axes_.at(static_cast<std::size_t>(axis)).vel_turns_s = vel_turns_s;
}

}  // namespace convoy::driver::odrive
