#pragma once
// The rejection tables' texts mark with '@' where the error must point.
#include <gtest/gtest.h>

#include <string>
#include <utility>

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

}  // namespace convoy::scenario::test_support
