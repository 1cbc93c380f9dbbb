#include "convoy/driver/pwm_frame.hpp"

#include <algorithm>

namespace convoy::driver::pwm {

namespace {

void PutU16(std::vector<std::uint8_t>& out, std::uint16_t value) {
  out.push_back(static_cast<std::uint8_t>(value & 0xFF));
  out.push_back(static_cast<std::uint8_t>(value >> 8));
}

std::uint16_t GetU16(std::span<const std::uint8_t> bytes, std::size_t at) {
  return static_cast<std::uint16_t>(bytes[at] | (bytes[at + 1] << 8));
}

std::int16_t GetI16(std::span<const std::uint8_t> bytes, std::size_t at) {
  return static_cast<std::int16_t>(GetU16(bytes, at));
}

std::vector<std::uint8_t> MakeFrame(std::uint8_t type, std::uint8_t sequence,
                                    const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> out;
  out.reserve(kHeaderBytes + payload.size() + kCrcBytes);
  out.push_back(kSync);
  out.push_back(type);
  out.push_back(sequence);
  out.push_back(static_cast<std::uint8_t>(payload.size()));
  out.insert(out.end(), payload.begin(), payload.end());
  PutU16(out, Crc16(std::span(out).subspan(1)));
  return out;
}

// The payload length of a frame type; 0 for a type of neither direction.
std::size_t PayloadBytes(std::uint8_t type) {
  switch (type) {
    case kTypeCommand:
      return kCommandPayloadBytes;
    case kTypeFeedback:
      return kFeedbackPayloadBytes;
    default:
      return 0;
  }
}

}  // namespace

std::uint16_t Crc16(std::span<const std::uint8_t> bytes) {
  std::uint16_t crc = 0xFFFF;
  for (const std::uint8_t byte : bytes) {
    crc = static_cast<std::uint16_t>(crc ^ (byte << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000) != 0 ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021)
                                : static_cast<std::uint16_t>(crc << 1);
    }
  }
  return crc;
}

std::vector<std::uint8_t> Encode(const Command& command) {
  std::vector<std::uint8_t> payload;
  for (const std::int16_t pwm : command.pwm) PutU16(payload, static_cast<std::uint16_t>(pwm));
  return MakeFrame(kTypeCommand, command.sequence, payload);
}

std::vector<std::uint8_t> Encode(const Feedback& feedback) {
  std::vector<std::uint8_t> payload;
  for (const std::int16_t speed : feedback.wheel_speed_mrad_s) {
    PutU16(payload, static_cast<std::uint16_t>(speed));
  }
  PutU16(payload, feedback.supply_mv);
  payload.push_back(feedback.faults);
  payload.push_back(feedback.applied_sequence);
  return MakeFrame(kTypeFeedback, feedback.sequence, payload);
}

std::vector<FrameDecoder::Frame> FrameDecoder::Feed(std::span<const std::uint8_t> bytes) {
  std::vector<Frame> out;
  for (const std::uint8_t byte : bytes) {
    if (buffer_.empty() && byte != kSync) {
      ++counts_.garbage_bytes;
      continue;
    }
    buffer_.push_back(byte);
    Drain(out);
  }
  return out;
}

void FrameDecoder::Silence() {
  if (buffer_.empty()) return;
  ++counts_.truncated;
  buffer_.clear();
}

void FrameDecoder::Drain(std::vector<Frame>& out) {
  // Drops the bad frame's sync byte and what precedes the next sync byte.
  const auto resync = [this] {
    const auto next = std::find(buffer_.begin() + 1, buffer_.end(), kSync);
    counts_.garbage_bytes += static_cast<std::uint64_t>(next - (buffer_.begin() + 1));
    buffer_.erase(buffer_.begin(), next);
  };
  while (buffer_.size() >= kHeaderBytes) {
    const std::uint8_t type = buffer_[1];
    const std::size_t length = buffer_[3];
    if (type != accepted_type_) {
      ++counts_.unknown_type;
      resync();
      continue;
    }
    if (length != PayloadBytes(type)) {
      ++counts_.wrong_length;
      resync();
      continue;
    }
    const std::size_t total = kHeaderBytes + length + kCrcBytes;
    if (buffer_.size() < total) return;
    const std::span<const std::uint8_t> frame(buffer_.data(), total);
    if (Crc16(frame.subspan(1, kHeaderBytes - 1 + length)) !=
        GetU16(frame, kHeaderBytes + length)) {
      ++counts_.bad_crc;
      resync();
      continue;
    }
    ++counts_.frames;
    out.emplace_back(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(total));
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(total));
    // What follows a valid frame must start with a sync byte; anything else is garbage.
    const auto next = std::find(buffer_.begin(), buffer_.end(), kSync);
    counts_.garbage_bytes += static_cast<std::uint64_t>(next - buffer_.begin());
    buffer_.erase(buffer_.begin(), next);
  }
}

std::optional<Command> ParseCommand(std::span<const std::uint8_t> frame) {
  if (frame.size() != kHeaderBytes + kCommandPayloadBytes + kCrcBytes || frame[1] != kTypeCommand) {
    return std::nullopt;
  }
  Command command;
  command.sequence = frame[2];
  for (std::size_t i = 0; i < 3; ++i) command.pwm[i] = GetI16(frame, kHeaderBytes + 2 * i);
  return command;
}

std::optional<Feedback> ParseFeedback(std::span<const std::uint8_t> frame) {
  if (frame.size() != kHeaderBytes + kFeedbackPayloadBytes + kCrcBytes ||
      frame[1] != kTypeFeedback) {
    return std::nullopt;
  }
  Feedback feedback;
  feedback.sequence = frame[2];
  for (std::size_t i = 0; i < 3; ++i) {
    feedback.wheel_speed_mrad_s[i] = GetI16(frame, kHeaderBytes + 2 * i);
  }
  feedback.supply_mv = GetU16(frame, kHeaderBytes + 6);
  feedback.faults = frame[kHeaderBytes + 8];
  feedback.applied_sequence = frame[kHeaderBytes + 9];
  return feedback;
}

}  // namespace convoy::driver::pwm
