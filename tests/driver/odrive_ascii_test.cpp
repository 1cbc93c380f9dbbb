// ODrive ASCII (torque control subset): the lines convoy-driver sends, what the simulated
// board makes of them, the replies, checksums and a line decoder that refuses junk.
#include "convoy/driver/odrive_ascii.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <variant>
#include <vector>

namespace convoy::driver::odrive {
namespace {

std::vector<std::uint8_t> BytesOf(const std::string& text) {
  return std::vector<std::uint8_t>(text.begin(), text.end());
}

std::string LineOf(const std::string& command) {  // without the '\n'
  EXPECT_FALSE(command.empty());
  EXPECT_EQ(command.back(), '\n');
  return command.substr(0, command.size() - 1);
}

TEST(OdriveAscii, TheHostsCommandsParseBackOnTheBoard) {
  std::string why;
  const auto torque = ParseRequest(LineOf(TorqueCommand(1, -0.125)), &why);
  ASSERT_TRUE(torque.has_value()) << why;
  ASSERT_TRUE(std::holds_alternative<SetTorque>(*torque));
  EXPECT_EQ(std::get<SetTorque>(*torque).axis, 1);
  EXPECT_EQ(std::get<SetTorque>(*torque).torque_nm, -0.125);
  EXPECT_EQ(TorqueCommand(0, 0.5), "c 0 0.500000\n");
  EXPECT_EQ(TorqueCommand(0, std::nan("")), "c 0 0.000000\n");  // never a NaN on the wire

  const auto feedback = ParseRequest(LineOf(FeedbackRequest(0)), &why);
  ASSERT_TRUE(feedback && std::holds_alternative<AskFeedback>(*feedback));
  EXPECT_EQ(std::get<AskFeedback>(*feedback).axis, 0);
  const auto watchdog = ParseRequest(LineOf(WatchdogFeed(1)), &why);
  ASSERT_TRUE(watchdog && std::holds_alternative<FeedWatchdog>(*watchdog));
  const auto read = ParseRequest(LineOf(ReadProperty("vbus_voltage")), &why);
  ASSERT_TRUE(read && std::holds_alternative<Read>(*read));
  EXPECT_EQ(std::get<Read>(*read).property, "vbus_voltage");
  const auto write = ParseRequest(LineOf(WriteProperty("axis0.requested_state", "8")), &why);
  ASSERT_TRUE(write && std::holds_alternative<Write>(*write));
  EXPECT_EQ(std::get<Write>(*write).property, "axis0.requested_state");
  EXPECT_EQ(std::get<Write>(*write).value, "8");
}

TEST(OdriveAscii, ChecksumsAndCommentsAreHonoured) {
  const std::string line = LineOf(WithChecksum("c 0 0.5"));
  std::string why;
  const auto ok = ParseRequest(line, &why);
  ASSERT_TRUE(ok.has_value()) << why;
  EXPECT_EQ(std::get<SetTorque>(*ok).torque_nm, 0.5);
  // The same line with one character changed: the checksum no longer matches.
  std::string tampered = line;
  tampered[4] = '9';
  EXPECT_FALSE(ParseRequest(tampered, &why).has_value());
  EXPECT_NE(why.find("checksum"), std::string::npos) << why;
  EXPECT_FALSE(ParseRequest("c 0 0.5*x", &why).has_value());
  EXPECT_TRUE(ParseRequest("f 1 ; the rear wheel", &why).has_value()) << why;
}

TEST(OdriveAscii, TheBoardRefusesWhatItCannotDoAndSaysWhy) {
  const struct {
    const char* line;
    const char* why;
  } cases[] = {
      {"", "empty line"},
      {"x 0", "unknown command 'x'"},
      {"c 2 0.1", "c: axis '2': expected 0 or 1"},
      {"c 0 nan", "c: torque 'nan': expected a finite number"},
      {"c 0 1e999", "c: torque '1e999': expected a finite number"},
      {"c 0 0.1abc", "c: torque '0.1abc': expected a finite number"},
      {"c 0", "c: expected 'c <axis> <torque_nm>'"},
      {"c 0 0.1 7", "c: expected 'c <axis> <torque_nm>'"},
      {"f", "f: expected 'f <axis>'"},
      {"u -1", "u: axis '-1': expected 0 or 1"},
      {"r", "r: expected 'r <property>'"},
      {"w axis0.requested_state", "w: expected 'w <property> <value>'"},
  };
  for (const auto& c : cases) {
    std::string why;
    EXPECT_FALSE(ParseRequest(c.line, &why).has_value()) << c.line;
    EXPECT_EQ(why, c.why) << c.line;
  }
}

TEST(OdriveAscii, RepliesParseAndJunkDoesNot) {
  const auto feedback = ParseFeedbackReply("12.5 -0.75");
  ASSERT_TRUE(feedback.has_value());
  EXPECT_EQ(feedback->pos_turns, 12.5);
  EXPECT_EQ(feedback->vel_turns_s, -0.75);
  EXPECT_FALSE(ParseFeedbackReply("12.5").has_value());
  EXPECT_FALSE(ParseFeedbackReply("12.5 fast").has_value());
  EXPECT_FALSE(ParseFeedbackReply("1 2 3").has_value());
  EXPECT_EQ(ParseNumberReply("24.1"), 24.1);
  EXPECT_FALSE(ParseNumberReply("invalid property").has_value());
}

TEST(OdriveAscii, TheLineDecoderSplitsAnyChunksAndDropsJunkLines) {
  LineDecoder decoder;
  std::vector<std::string> lines;
  const std::string stream = "c 0 0.1\r\nf 1\n" + std::string(200, 'a') + "\nc 1 \x01\x02\nu 0\n";
  for (std::size_t at = 0; at < stream.size(); at += 5) {
    for (std::string& line : decoder.Feed(BytesOf(stream.substr(at, 5)))) {
      lines.push_back(std::move(line));
    }
  }
  EXPECT_EQ(lines, (std::vector<std::string>{"c 0 0.1", "f 1", "u 0"}));
  EXPECT_EQ(decoder.counts().lines, 3u);
  EXPECT_EQ(decoder.counts().overlong, 1u);
  EXPECT_EQ(decoder.counts().binary, 1u);
}

}  // namespace
}  // namespace convoy::driver::odrive
