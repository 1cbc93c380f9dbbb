// convoy::view::ModeAfter: a robot's agent mode as the run's events tell it (the live view's
// "mode" field), through the events that change it and past the ones that do not.
#include <gtest/gtest.h>

#include "convoy/view/convoy_view.hpp"

namespace convoy::view {
namespace {

using domain::EventKind;

TEST(ConvoyViewMode, BrakingLossAndReturnFollowTheEvents) {
  std::string mode = "running";
  mode = ModeAfter(mode, EventKind::kSafeStop);
  EXPECT_EQ(mode, "safe_stop");
  mode = ModeAfter(mode, EventKind::kSafeStopLeft);
  EXPECT_EQ(mode, "running");
  mode = ModeAfter(mode, EventKind::kDiverged);
  EXPECT_EQ(mode, "diverged");
  mode = ModeAfter(mode, EventKind::kRobotLost);
  EXPECT_EQ(mode, "lost");
  mode = ModeAfter(mode, EventKind::kRobotRejoined);
  EXPECT_EQ(mode, "running");
}

TEST(ConvoyViewMode, EventsAboutSomethingElseLeaveTheModeAsItWas) {
  for (const EventKind kind : {EventKind::kRechained, EventKind::kDeadlineMiss, EventKind::kCommand,
                               EventKind::kFaultStop, EventKind::kTorqueTimeout}) {
    EXPECT_EQ(ModeAfter("safe_stop", kind), "safe_stop") << domain::ToString(kind);
    EXPECT_EQ(ModeAfter("running", kind), "running") << domain::ToString(kind);
  }
}

}  // namespace
}  // namespace convoy::view
