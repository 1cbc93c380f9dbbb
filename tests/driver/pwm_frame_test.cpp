// convoy-pwm/1 frames: round trips, and every corruption (bad CRC, a frame cut short, a wrong
// length, garbage between frames, an unknown type) rejected and counted, with the decoder
// finding the next valid frame.
#include "convoy/driver/pwm_frame.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace convoy::driver::pwm {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes Concat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& part : parts) out.insert(out.end(), part.begin(), part.end());
  return out;
}

Command SomeCommand(std::uint8_t sequence) {
  Command command;
  command.sequence = sequence;
  command.pwm = {static_cast<std::int16_t>(-255), 0, static_cast<std::int16_t>(84 + sequence)};
  return command;
}

TEST(PwmFrame, CrcIsCcittFalse) {
  const std::string check = "123456789";
  EXPECT_EQ(Crc16(std::span(reinterpret_cast<const std::uint8_t*>(check.data()), check.size())),
            0x29B1);
}

TEST(PwmFrame, CommandAndFeedbackRoundTrip) {
  const Command command = SomeCommand(7);
  const Bytes wire = Encode(command);
  ASSERT_EQ(wire.size(), kHeaderBytes + kCommandPayloadBytes + kCrcBytes);
  EXPECT_EQ(wire[0], kSync);
  FrameDecoder board(kTypeCommand);
  const auto frames = board.Feed(wire);
  ASSERT_EQ(frames.size(), 1u);
  const std::optional<Command> back = ParseCommand(frames[0]);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->sequence, 7);
  EXPECT_EQ(back->pwm, command.pwm);
  EXPECT_FALSE(ParseFeedback(frames[0]).has_value());

  Feedback feedback;
  feedback.sequence = 200;
  feedback.wheel_speed_mrad_s = {-32768, 1234, 32767};
  feedback.supply_mv = 11950;
  feedback.faults = kFaultTimeout | kFaultUnderVoltage;
  feedback.applied_sequence = 7;
  FrameDecoder host(kTypeFeedback);
  const auto replies = host.Feed(Encode(feedback));
  ASSERT_EQ(replies.size(), 1u);
  const std::optional<Feedback> got = ParseFeedback(replies[0]);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->sequence, 200);
  EXPECT_EQ(got->wheel_speed_mrad_s, feedback.wheel_speed_mrad_s);
  EXPECT_EQ(got->supply_mv, 11950);
  EXPECT_EQ(got->faults, kFaultTimeout | kFaultUnderVoltage);
  EXPECT_EQ(got->applied_sequence, 7);
  EXPECT_EQ(host.counts().Errors(), 0u);
  EXPECT_EQ(host.counts().garbage_bytes, 0u);
}

TEST(PwmFrame, AnyChunkingGivesTheSameFrames) {
  Bytes stream;
  for (std::uint8_t s = 0; s < 20; ++s) {
    const Bytes frame = Encode(SomeCommand(s));
    stream.insert(stream.end(), frame.begin(), frame.end());
  }
  std::mt19937 random(42);
  for (int trial = 0; trial < 50; ++trial) {
    FrameDecoder decoder(kTypeCommand);
    std::vector<std::uint8_t> sequences;
    for (std::size_t at = 0; at < stream.size();) {
      const std::size_t chunk = std::min<std::size_t>(1 + random() % 13, stream.size() - at);
      for (const auto& frame : decoder.Feed(std::span(stream).subspan(at, chunk))) {
        sequences.push_back(ParseCommand(frame)->sequence);
      }
      at += chunk;
    }
    ASSERT_EQ(sequences.size(), 20u);
    for (std::uint8_t s = 0; s < 20; ++s) EXPECT_EQ(sequences[s], s);
    EXPECT_EQ(decoder.counts().Errors(), 0u);
    EXPECT_EQ(decoder.pending_bytes(), 0u);
  }
}

TEST(PwmFrame, ABadCrcIsCountedAndTheNextFrameStillDecodes) {
  Bytes bad = Encode(SomeCommand(1));
  bad[5] ^= 0x40;  // a flipped payload bit
  FrameDecoder decoder(kTypeCommand);
  const auto frames = decoder.Feed(Concat({bad, Encode(SomeCommand(2))}));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(ParseCommand(frames[0])->sequence, 2);
  EXPECT_EQ(decoder.counts().bad_crc, 1u);
  Bytes bad_crc_byte = Encode(SomeCommand(3));
  bad_crc_byte.back() ^= 0x01;
  EXPECT_TRUE(decoder.Feed(bad_crc_byte).empty());
  EXPECT_EQ(decoder.counts().bad_crc, 2u);
  EXPECT_EQ(decoder.counts().frames, 1u);
}

TEST(PwmFrame, GarbageBetweenFramesIsSkippedAndCounted) {
  const Bytes garbage = {0x00, 0x13, 0xFF, 0x42, 0x5A};
  FrameDecoder decoder(kTypeCommand);
  const auto frames = decoder.Feed(
      Concat({garbage, Encode(SomeCommand(1)), garbage, Encode(SomeCommand(2)), garbage}));
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(ParseCommand(frames[1])->sequence, 2);
  EXPECT_EQ(decoder.counts().garbage_bytes, 3 * garbage.size());
  EXPECT_EQ(decoder.counts().Errors(), 0u);
}

TEST(PwmFrame, ASyncByteInsideGarbageDoesNotHideTheFrameBehindIt) {
  // A stray 0xA5 followed by bytes that make a wrong length, then a real frame.
  FrameDecoder decoder(kTypeCommand);
  const auto frames =
      decoder.Feed(Concat({{kSync, kTypeCommand, 0x00, 0x09}, Encode(SomeCommand(5))}));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(ParseCommand(frames[0])->sequence, 5);
  EXPECT_EQ(decoder.counts().wrong_length, 1u);
}

TEST(PwmFrame, AWrongLengthOrTypeIsRefused) {
  Bytes wrong_length = Encode(SomeCommand(1));
  wrong_length[3] = 5;
  FrameDecoder decoder(kTypeCommand);
  EXPECT_TRUE(decoder.Feed(wrong_length).empty());
  EXPECT_EQ(decoder.counts().wrong_length, 1u);
  // A feedback frame on the board's line (or any other type) is not a command.
  Feedback feedback;
  EXPECT_TRUE(decoder.Feed(Encode(feedback)).empty());
  EXPECT_EQ(decoder.counts().unknown_type, 1u);
  Bytes unknown = Encode(SomeCommand(1));
  unknown[1] = 0x33;
  EXPECT_TRUE(decoder.Feed(unknown).empty());
  EXPECT_EQ(decoder.counts().unknown_type, 2u);
  EXPECT_EQ(decoder.counts().frames, 0u);
  // And still in step afterwards.
  EXPECT_EQ(decoder.Feed(Encode(SomeCommand(9))).size(), 1u);
}

TEST(PwmFrame, AFrameCutShortBySilenceIsDroppedAndCounted) {
  const Bytes frame = Encode(SomeCommand(1));
  FrameDecoder decoder(kTypeCommand);
  EXPECT_TRUE(decoder.Feed(std::span(frame).first(7)).empty());
  EXPECT_EQ(decoder.pending_bytes(), 7u);
  decoder.Silence();
  EXPECT_EQ(decoder.counts().truncated, 1u);
  EXPECT_EQ(decoder.pending_bytes(), 0u);
  decoder.Silence();  // nothing pending: nothing counted
  EXPECT_EQ(decoder.counts().truncated, 1u);
  EXPECT_EQ(decoder.Feed(frame).size(), 1u);
}

TEST(PwmFrame, RandomBytesNeverCrashOrGrowTheBuffer) {
  std::mt19937 random(7);
  FrameDecoder decoder(kTypeCommand);
  Bytes noise(100000);
  for (std::uint8_t& b : noise) b = static_cast<std::uint8_t>(random());
  for (std::size_t at = 0; at < noise.size(); at += 97) {
    decoder.Feed(std::span(noise).subspan(at, std::min<std::size_t>(97, noise.size() - at)));
    ASSERT_LE(decoder.pending_bytes(), kMaxFrameBytes);
  }
  // A real frame after all that still gets through.
  decoder.Silence();
  EXPECT_EQ(decoder.Feed(Encode(SomeCommand(3))).size(), 1u);
}

}  // namespace
}  // namespace convoy::driver::pwm
