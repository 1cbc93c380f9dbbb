#pragma once
// The rejection tables of the scenario and robot-file loaders: each case's text marks with '@'
// where the error must point.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <ostream>
#include <string>
#include <utility>

#include "convoy/scenario/scenario.hpp"

namespace convoy::scenario::test_support {

// Removes the '@' marker and returns its 1-based (line, column).
inline std::pair<int, int> TakeMarker(std::string& text) {
  const std::size_t at = text.find('@');
  EXPECT_NE(at, std::string::npos) << "test case without '@' marker";
  EXPECT_EQ(text.find('@', at + 1), std::string::npos) << "test case with two '@' markers";
  int line = 1, column = 1;
  for (std::size_t i = 0; i < at; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  text.erase(at, 1);
  return {line, column};
}

struct RejectionCase {
  std::string name;
  std::string text;        // '@' marks where the error must point
  std::string field_path;  // empty for syntax errors
  std::string problem;     // a substring of the message
};

inline std::ostream& operator<<(std::ostream& out, const RejectionCase& c) { return out << c.name; }

// `parse(text, source)` must throw a ScenarioError at the marker's line and column, naming the
// case's field path, with its problem in the message.
template <typename Parse>
void ExpectRejected(const RejectionCase& c, Parse&& parse) {
  std::string text = c.text;
  const auto [line, column] = TakeMarker(text);
  const std::string source = "bad-" + c.name + ".pbtxt";
  try {
    parse(text, source);
    FAIL() << "accepted:\n" << text;
  } catch (const ScenarioError& error) {
    std::string expected_prefix =
        source + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
    if (!c.field_path.empty()) expected_prefix += c.field_path + ": ";
    EXPECT_THAT(error.what(), ::testing::HasSubstr(expected_prefix)) << "text:\n" << text;
    EXPECT_THAT(error.what(), ::testing::HasSubstr(c.problem));
    EXPECT_EQ(error.source(), source);
    EXPECT_EQ(error.line(), line);
    EXPECT_EQ(error.column(), column);
    EXPECT_EQ(error.field_path(), c.field_path);
  }
}

}  // namespace convoy::scenario::test_support
