#pragma once
// ODrive's ASCII protocol, the subset convoy-driver speaks to an ODrive in torque control mode
// (two axes per board: a three-wheel robot takes two boards) and the simulated board answers
// (docs/driver-protocols.md). One command per line, ending in '\n'; an optional GCode-style
// checksum "*N" (N = XOR of every byte before the '*') and a comment after ';':
//
//   c <axis> <torque_nm>      torque set-point (Nm); feeds the axis watchdog
//   f <axis>                  feedback request; the reply is "<pos_turns> <vel_turns_s>\n"
//   u <axis>                  feeds the axis watchdog
//   r <property>              read, e.g. "r vbus_voltage"; the reply is the value and '\n'
//   w <property> <value>      write, e.g. "w axis0.requested_state 8" (closed loop)
//
// Pure: no I/O, no clock.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace convoy::driver::odrive {

inline constexpr int kAxesPerBoard = 2;
inline constexpr std::size_t kMaxLineBytes = 128;  // longer lines are refused

// Host side: the lines to send (each ends in '\n').
std::string TorqueCommand(int axis, double torque_nm);
std::string FeedbackRequest(int axis);
std::string WatchdogFeed(int axis);
std::string ReadProperty(std::string_view property);
std::string WriteProperty(std::string_view property, std::string_view value);
// `line` (no '\n') with its checksum appended: "c 0 0.5" -> "c 0 0.5*NN\n".
std::string WithChecksum(std::string_view line);

struct FeedbackReply {
  double pos_turns = 0.0;
  double vel_turns_s = 0.0;
};
// Replies (one line, without '\n'); nullopt for anything else than the expected numbers.
std::optional<FeedbackReply> ParseFeedbackReply(std::string_view line);
std::optional<double> ParseNumberReply(std::string_view line);

// Board side: what a line asks.
struct SetTorque {
  int axis = 0;
  double torque_nm = 0.0;
};
struct AskFeedback {
  int axis = 0;
};
struct FeedWatchdog {
  int axis = 0;
};
struct Read {
  std::string property;
};
struct Write {
  std::string property;
  std::string value;
};
using Request = std::variant<SetTorque, AskFeedback, FeedWatchdog, Read, Write>;

// The request of one line (without '\n'); nullopt with `why` set for a line a board refuses
// (unknown command, axis not 0/1, a number that is not finite, a wrong checksum, extra fields).
std::optional<Request> ParseRequest(std::string_view line, std::string* why);

struct LineCounts {
  std::uint64_t lines = 0;     // complete lines handed out
  std::uint64_t overlong = 0;  // lines longer than kMaxLineBytes, dropped
  std::uint64_t binary = 0;    // lines with a byte that is not printable ASCII, dropped
};

// Splits a byte stream into lines ("\r\n" or "\n"), in any chunks.
class LineDecoder {
 public:
  std::vector<std::string> Feed(std::span<const std::uint8_t> bytes);
  const LineCounts& counts() const { return counts_; }

 private:
  std::string line_;
  bool overlong_ = false;
  bool binary_ = false;
  LineCounts counts_;
};

}  // namespace convoy::driver::odrive
