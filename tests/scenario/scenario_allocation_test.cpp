// Hot-loop property: Disturbance::Evaluate allocates nothing. Global operator new/delete are
// replaced in this test binary by counting versions.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "allocation_counter.hpp"
#include "convoy/scenario/scenario.hpp"

namespace convoy::scenario {
namespace {

TEST(ScenarioDisturbance, EvaluateAllocatesNothing) {
  const Scenario scenario =
      LoadScenario(std::filesystem::path(CONVOY_SCENARIO_DIR) / "paper-sim.pbtxt");
  const Disturbance& psi = scenario.Robot(2).disturbance;
  control::Vec3 sum = control::Vec3::Zero();
  const long before = convoy::testing::AllocationCount();
  for (int k = 0; k < 6000; ++k) sum += psi.Evaluate(0.01 * k);
  EXPECT_EQ(convoy::testing::AllocationCount() - before, 0);
  EXPECT_TRUE(sum.allFinite());
}

}  // namespace
}  // namespace convoy::scenario
