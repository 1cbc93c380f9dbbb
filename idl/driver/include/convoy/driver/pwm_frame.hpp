#pragma once
// The binary frame protocol between convoy-driver and a custom (Arduino-class) motor board,
// "convoy-pwm/1" (docs/driver-protocols.md). Every frame, either way:
//
//   byte 0      0xA5 (sync)
//   byte 1      type
//   byte 2      sequence number (u8, wraps)
//   byte 3      payload length N (must equal the type's length)
//   4 .. 3+N    payload, little-endian
//   4+N, 5+N    CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) of bytes 1 .. 3+N, little-endian
//
//   type 0x01  host -> board  wheel PWM command: 3 x int16 PWM (-max_pwm..max_pwm), N = 6
//   type 0x81  board -> host  feedback: 3 x int16 wheel speed in mrad/s, u16 supply in mV,
//                             u8 fault flags (BoardFault), u8 sequence number of the last
//                             command applied, N = 10
//
// The board stops its motors when no valid command arrived for its timeout (kBoardTimeoutMs)
// and says so in the fault flags until the next valid command. FrameDecoder takes a byte
// stream in any chunks, resynchronises after garbage, a bad CRC or a wrong length, and counts
// each. Pure: no I/O, no clock.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace convoy::driver::pwm {

inline constexpr std::uint8_t kSync = 0xA5;
inline constexpr std::uint8_t kTypeCommand = 0x01;
inline constexpr std::uint8_t kTypeFeedback = 0x81;
inline constexpr std::size_t kHeaderBytes = 4;  // sync, type, sequence, length
inline constexpr std::size_t kCrcBytes = 2;
inline constexpr std::size_t kCommandPayloadBytes = 6;
inline constexpr std::size_t kFeedbackPayloadBytes = 10;
inline constexpr std::size_t kMaxFrameBytes = kHeaderBytes + kFeedbackPayloadBytes + kCrcBytes;
// The board-side timeout: no valid command for this long and the board stops the motors.
inline constexpr int kBoardTimeoutMs = 100;

enum BoardFault : std::uint8_t {
  kFaultTimeout = 0x01,       // no valid command within kBoardTimeoutMs: motors stopped
  kFaultOverCurrent = 0x02,   // a motor driver tripped
  kFaultUnderVoltage = 0x04,  // supply below the board's minimum: motors stopped
  kFaultBadFrame = 0x08,      // the board received a corrupt frame since its last feedback
};

struct Command {
  std::uint8_t sequence = 0;
  std::array<std::int16_t, 3> pwm{};
};

struct Feedback {
  std::uint8_t sequence = 0;
  std::array<std::int16_t, 3> wheel_speed_mrad_s{};
  std::uint16_t supply_mv = 0;
  std::uint8_t faults = 0;  // BoardFault bits
  std::uint8_t applied_sequence = 0;
};

// CRC-16/CCITT-FALSE of `bytes` (check value of "123456789": 0x29B1).
std::uint16_t Crc16(std::span<const std::uint8_t> bytes);

std::vector<std::uint8_t> Encode(const Command& command);
std::vector<std::uint8_t> Encode(const Feedback& feedback);

struct DecoderCounts {
  std::uint64_t frames = 0;         // valid frames decoded
  std::uint64_t garbage_bytes = 0;  // bytes skipped looking for a sync byte
  std::uint64_t bad_crc = 0;        // complete frames whose CRC did not match
  std::uint64_t wrong_length = 0;   // a length byte that is not the type's length
  std::uint64_t unknown_type = 0;   // a type this decoder does not take
  std::uint64_t truncated = 0;      // a frame cut short by silence on the line (Silence())
  std::uint64_t Errors() const { return bad_crc + wrong_length + unknown_type + truncated; }
};

// A stream of frames of one direction: a decoder for the board takes commands, one for the
// host takes feedback.
class FrameDecoder {
 public:
  using Frame = std::vector<std::uint8_t>;  // a whole valid frame, sync to CRC

  explicit FrameDecoder(std::uint8_t accepted_type) : accepted_type_(accepted_type) {}

  // Takes the next bytes of the stream; returns the frames they completed, in order. After a
  // bad frame the decoder looks for the next sync byte from the byte after the bad frame's
  // sync, so a valid frame right behind garbage is still found.
  std::vector<Frame> Feed(std::span<const std::uint8_t> bytes);
  // The line has been quiet for longer than a frame takes: a partial frame is dropped (and
  // counted as truncated). The I/O layer calls it (e.g. after 20 ms without a byte).
  void Silence();

  const DecoderCounts& counts() const { return counts_; }
  std::size_t pending_bytes() const { return buffer_.size(); }

 private:
  // Decodes from the start of buffer_ as far as it can; appends frames to `out`.
  void Drain(std::vector<Frame>& out);

  std::uint8_t accepted_type_;
  std::vector<std::uint8_t> buffer_;  // at most kMaxFrameBytes: from a sync byte on
  DecoderCounts counts_;
};

// The payload of a valid frame (from FrameDecoder) of that type; nullopt for another type.
std::optional<Command> ParseCommand(std::span<const std::uint8_t> frame);
std::optional<Feedback> ParseFeedback(std::span<const std::uint8_t> frame);

}  // namespace convoy::driver::pwm
