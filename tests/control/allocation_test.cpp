// Hot-loop property: a control step (LeaderStep, FollowerStep, StepGpio) allocates nothing.
// Global operator new/delete are replaced in this test binary by counting versions.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#include "allocation_counter.hpp"
#include "convoy/control/controller.hpp"
#include "convoy/control/gpio.hpp"
#include "convoy/control/trajectory.hpp"

namespace convoy::control {
namespace {

using convoy::testing::AllocationsIn;

constexpr double kDt = 0.01;

TEST(Allocation, CounterSeesAllocations) {
  // The property below is only worth something if the counter can see an allocation.
  const long counted = AllocationsIn([] {
    auto vector = std::make_unique<std::vector<double>>(100);
    EXPECT_EQ(vector->size(), 100u);
  });
  EXPECT_EQ(counted, 2);
}

TEST(Allocation, ControlStepsAllocateNothing) {
  const OmniParams robot;
  for (ControllerKind kind : {ControllerKind::kAdrc, ControllerKind::kSlidingMode}) {
    // Building parameters may allocate (it does not have to); stepping must not.
    const ControllerParams leader = PaperLeaderParams(robot, kind, kDt);
    const ControllerParams follower = PaperFollowerParams(robot, kind, kDt);
    const Trajectory reference = Lissajous{};
    const FormationReference eta_reference;
    ControllerState leader_state, follower_state;
    double checksum = 0.0;
    const long counted = AllocationsIn([&] {
      for (int k = 0; k < 1000; ++k) {
        const double t = k * kDt;
        const Vec3 q_leader(0.6 + 0.01 * std::sin(t), 0.4, 0.05 * t);
        const Vec3 q_follower(0.85, 0.032 + 0.01 * std::cos(t), 0.0);
        const ControlOutput l =
            LeaderStep(leader, leader_state, q_leader, Evaluate(reference, t).q, kDt);
        const ControlOutput f = FollowerStep(follower, follower_state, q_leader, q_follower,
                                             Evaluate(eta_reference, t), kDt);
        checksum += l.tau_nm.sum() + f.tau_nm.sum();
        // Rejected steps are on the hot path too.
        LeaderStep(leader, leader_state, Vec3::Constant(std::nan("")), Vec3::Zero(), kDt);
        FollowerStep(follower, follower_state, q_follower, q_follower, Vec3::Zero(), kDt);
      }
    });
    EXPECT_EQ(counted, 0) << ToString(kind);
    EXPECT_TRUE(std::isfinite(checksum));
  }
  const DiscreteGpio gpio = FollowerObserver(GpioPoles{}, kDt);
  GpioState state;
  ResetGpio(state, Vec3::Zero());
  EXPECT_EQ(AllocationsIn([&] {
              for (int k = 0; k < 1000; ++k)
                StepGpio(gpio, state, Vec3(0.1, 0.2, 0.3), Vec3::Ones());
            }),
            0);
}

}  // namespace
}  // namespace convoy::control
