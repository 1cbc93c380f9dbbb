#include "convoy/driver/odrive_ascii.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace convoy::driver::odrive {

namespace {

std::string_view Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) {
    text.remove_suffix(1);
  }
  return text;
}

std::vector<std::string_view> Fields(std::string_view text) {
  std::vector<std::string_view> fields;
  while (true) {
    text = Trim(text);
    if (text.empty()) return fields;
    const std::size_t end = text.find_first_of(" \t");
    fields.push_back(text.substr(0, end));
    if (end == std::string_view::npos) return fields;
    text.remove_prefix(end);
  }
}

std::optional<double> Number(std::string_view text) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::optional<int> Axis(std::string_view text) {
  if (text == "0") return 0;
  if (text == "1") return 1;
  return std::nullopt;
}

std::uint8_t Checksum(std::string_view text) {
  std::uint8_t sum = 0;
  for (const char c : text) sum = static_cast<std::uint8_t>(sum ^ static_cast<std::uint8_t>(c));
  return sum;
}

std::string Line(const char* format, int axis) {
  char text[32];
  std::snprintf(text, sizeof text, format, axis);
  return text;
}

}  // namespace

std::string TorqueCommand(int axis, double torque_nm) {
  char text[64];
  std::snprintf(text, sizeof text, "c %d %.6f\n", axis, std::isfinite(torque_nm) ? torque_nm : 0.0);
  return text;
}

std::string FeedbackRequest(int axis) { return Line("f %d\n", axis); }
std::string WatchdogFeed(int axis) { return Line("u %d\n", axis); }

std::string ReadProperty(std::string_view property) { return "r " + std::string(property) + "\n"; }

std::string WriteProperty(std::string_view property, std::string_view value) {
  return "w " + std::string(property) + " " + std::string(value) + "\n";
}

std::string WithChecksum(std::string_view line) {
  return std::string(line) + "*" + std::to_string(Checksum(line)) + "\n";
}

std::optional<FeedbackReply> ParseFeedbackReply(std::string_view line) {
  const std::vector<std::string_view> fields = Fields(line);
  if (fields.size() != 2) return std::nullopt;
  const std::optional<double> pos = Number(fields[0]);
  const std::optional<double> vel = Number(fields[1]);
  if (!pos || !vel) return std::nullopt;
  return FeedbackReply{*pos, *vel};
}

std::optional<double> ParseNumberReply(std::string_view line) {
  const std::vector<std::string_view> fields = Fields(line);
  if (fields.size() != 1) return std::nullopt;
  return Number(fields[0]);
}

std::optional<Request> ParseRequest(std::string_view line, std::string* why) {
  const auto refuse = [why](std::string text) -> std::optional<Request> {
    if (why != nullptr) *why = std::move(text);
    return std::nullopt;
  };
  std::string_view body = line.substr(0, line.find(';'));  // the comment goes
  if (const std::size_t star = body.find('*'); star != std::string_view::npos) {
    const std::string_view given = Trim(body.substr(star + 1));
    unsigned value = 0;
    const auto [end, error] = std::from_chars(given.data(), given.data() + given.size(), value);
    if (error != std::errc() || end != given.data() + given.size() || value > 255) {
      return refuse("checksum '" + std::string(given) + "': expected 0..255");
    }
    if (value != Checksum(body.substr(0, star))) {
      return refuse("checksum " + std::to_string(value) + ": expected " +
                    std::to_string(Checksum(body.substr(0, star))));
    }
    body = body.substr(0, star);
  }
  const std::vector<std::string_view> f = Fields(body);
  if (f.empty()) return refuse("empty line");
  const std::string command(f[0]);
  const auto axis_of = [&]() { return f.size() > 1 ? Axis(f[1]) : std::nullopt; };
  if (command == "c") {
    if (f.size() != 3) return refuse("c: expected 'c <axis> <torque_nm>'");
    const std::optional<int> axis = axis_of();
    if (!axis) return refuse("c: axis '" + std::string(f[1]) + "': expected 0 or 1");
    const std::optional<double> torque = Number(f[2]);
    if (!torque) return refuse("c: torque '" + std::string(f[2]) + "': expected a finite number");
    return SetTorque{*axis, *torque};
  }
  if (command == "f" || command == "u") {
    if (f.size() != 2) return refuse(command + ": expected '" + command + " <axis>'");
    const std::optional<int> axis = axis_of();
    if (!axis) return refuse(command + ": axis '" + std::string(f[1]) + "': expected 0 or 1");
    if (command == "f") return AskFeedback{*axis};
    return FeedWatchdog{*axis};
  }
  if (command == "r") {
    if (f.size() != 2) return refuse("r: expected 'r <property>'");
    return Read{std::string(f[1])};
  }
  if (command == "w") {
    if (f.size() != 3) return refuse("w: expected 'w <property> <value>'");
    return Write{std::string(f[1]), std::string(f[2])};
  }
  return refuse("unknown command '" + command + "'");
}

std::vector<std::string> LineDecoder::Feed(std::span<const std::uint8_t> bytes) {
  std::vector<std::string> lines;
  for (const std::uint8_t byte : bytes) {
    if (byte == '\n') {
      if (overlong_) {
        ++counts_.overlong;
      } else if (binary_) {
        ++counts_.binary;
      } else {
        if (!line_.empty() && line_.back() == '\r') line_.pop_back();
        ++counts_.lines;
        lines.push_back(std::move(line_));
      }
      line_.clear();
      overlong_ = binary_ = false;
      continue;
    }
    if (overlong_) continue;
    if (line_.size() >= kMaxLineBytes) {
      overlong_ = true;
      line_.clear();
      continue;
    }
    if ((byte < 0x20 && byte != '\t' && byte != '\r') || byte > 0x7E) binary_ = true;
    line_.push_back(static_cast<char>(byte));
  }
  return lines;
}

}  // namespace convoy::driver::odrive
