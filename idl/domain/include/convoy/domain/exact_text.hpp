#pragma once
// Numbers as text that reads back as the same number, for the command lines one convoy process
// writes and another parses (std::to_string would turn 1e-7 into "0.000000").
#include <array>
#include <charconv>
#include <string>

namespace convoy::domain {

// The shortest decimal text that strtod reads back as exactly `value` ("0.5", "31", "1e-07").
inline std::string ExactText(double value) {
  std::array<char, 32> text{};
  const auto [end, error] = std::to_chars(text.data(), text.data() + text.size(), value);
  return error == std::errc() ? std::string(text.data(), end) : std::to_string(value);
}

}  // namespace convoy::domain
