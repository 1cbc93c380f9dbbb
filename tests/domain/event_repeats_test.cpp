// EventRepeats: an event of the same stamp, kind, robot and detail is a repeat; any one field
// different makes another event; memory is bounded (the oldest are forgotten first).
#include "convoy/domain/event_repeats.hpp"

#include <gtest/gtest.h>

#include <string>

namespace convoy::domain {
namespace {

TEST(EventRepeats, TheSameEventTwiceIsARepeatAndAnyFieldMakesAnother) {
  EventRepeats repeats;
  EXPECT_TRUE(repeats.FirstTime(10, "convoy_admitted", 0, "every robot alive"));
  EXPECT_FALSE(repeats.FirstTime(10, "convoy_admitted", 0, "every robot alive"));
  EXPECT_TRUE(repeats.FirstTime(11, "convoy_admitted", 0, "every robot alive"));
  EXPECT_TRUE(repeats.FirstTime(10, "robot_lost", 0, "every robot alive"));
  EXPECT_TRUE(repeats.FirstTime(10, "convoy_admitted", 3, "every robot alive"));
  EXPECT_TRUE(repeats.FirstTime(10, "convoy_admitted", 0, "every robot alive "));
  // The fields are kept apart: moving text from one to the next is another event.
  EXPECT_TRUE(repeats.FirstTime(1, "a", 0, "b"));
  EXPECT_TRUE(repeats.FirstTime(1, "a", 0, std::string("\0b", 2)));
  EXPECT_TRUE(repeats.FirstTime(-1, "a", 0, "b"));
  EXPECT_FALSE(repeats.FirstTime(-1, "a", 0, "b"));
}

TEST(EventRepeats, RemembersAtMostItsCapacityForgettingTheOldestFirst) {
  EventRepeats repeats(3);
  for (int stamp = 0; stamp < 3; ++stamp) EXPECT_TRUE(repeats.FirstTime(stamp, "k", 0, ""));
  EXPECT_FALSE(repeats.FirstTime(0, "k", 0, ""));  // all three remembered
  EXPECT_TRUE(repeats.FirstTime(3, "k", 0, ""));   // a fourth: stamp 0 is forgotten
  EXPECT_TRUE(repeats.FirstTime(0, "k", 0, ""));   // so it counts again (and 1 goes)
  EXPECT_FALSE(repeats.FirstTime(2, "k", 0, ""));
  EXPECT_FALSE(repeats.FirstTime(3, "k", 0, ""));
  EXPECT_TRUE(repeats.FirstTime(1, "k", 0, ""));
}

}  // namespace
}  // namespace convoy::domain
