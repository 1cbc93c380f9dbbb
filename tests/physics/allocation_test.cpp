// Hot-loop property: Plant::Step and PoseSensor::Measure allocate nothing, neither through
// operator new nor through Bullet's allocator (btAlignedAlloc, hooked here), once a scene's
// contact pairs exist. Global operator new/delete are replaced in this binary by counting ones.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

#include <LinearMath/btAlignedAllocator.h>

#include "allocation_counter.hpp"
#include "convoy/physics/plant.hpp"
#include "test_support.hpp"

namespace {
void* BulletAllocate(std::size_t size) {
  convoy::testing::CountAllocation();
  return std::malloc(size);
}
void BulletFree(void* p) { std::free(p); }
}  // namespace

namespace convoy::physics {
namespace {

using convoy::testing::AllocationsIn;

using testing::At;
using testing::OmniParams;
using testing::Vec3;

// Both allocators count (Bullet's default one is malloc, so blocks allocated before the hook
// are freed correctly by BulletFree).
class Allocation : public ::testing::Test {
 protected:
  void SetUp() override { btAlignedAllocSetCustom(BulletAllocate, BulletFree); }
  void TearDown() override { btAlignedAllocSetCustom(nullptr, nullptr); }
};

TEST_F(Allocation, CounterSeesBothAllocators) {
  // Direct calls: a new-expression's allocation may be elided by the compiler (C++14).
  EXPECT_EQ(AllocationsIn([] { ::operator delete(::operator new(64)); }), 1);
  EXPECT_EQ(AllocationsIn([] { btAlignedFree(btAlignedAlloc(64, 16)); }), 1);
}

TEST_F(Allocation, StepsAllocateNothing) {
  const std::vector<OmniParams> robots(3);
  // Robots 0 and 1 touch from the start and stay pressed together; robot 2 is on a platform
  // with friction.
  const std::vector<RobotState> initial = {At(0, 0), At(0.3, 0), At(3, 3)};
  BulletConfig config;
  config.viscous_friction_n_s_per_m = 0.5;
  config.coulomb_friction_n = 0.2;
  config.platforms.push_back({2.0, 4.0, 2.0, 4.0, 0.1, 0.0});
  config.obstacles.push_back({-3.0, 0.0, 0.3});
  BulletPlant bullet(robots, initial, config);
  ModelPlant model(robots, initial, 4);
  SensorConfig sensor_config;
  sensor_config.position_noise_stddev_m = 0.001;
  sensor_config.latency_s = 0.02;
  PoseSensor sensor(sensor_config, robots.size(), 0.01);
  const OmniParams p;
  const std::vector<Vec3> tau = {testing::TorquesFor(p, 0.0, Vec3(3, 0, 0)),
                                 testing::TorquesFor(p, 0.0, Vec3(-3, 0, 0)),
                                 Vec3(0.01, 0.02, 0.0)};
  const std::vector<Vec3> psi(robots.size(), Vec3(0.01, 0.0, 0.0));
  for (int k = 0; k < 20; ++k) bullet.Step(tau, psi, 0.01);  // contact pairs come into being
  double checksum = 0.0;
  const long counted = AllocationsIn([&] {
    for (int k = 0; k < 100; ++k) {
      bullet.Step(tau, psi, 0.01);
      model.Step(tau, psi, 0.01);
      for (std::size_t i = 0; i < robots.size(); ++i) {
        checksum += sensor.Measure(i, bullet.state(i)).sum();
      }
    }
  });
  EXPECT_EQ(counted, 0);
  EXPECT_TRUE(std::isfinite(checksum));
}

}  // namespace
}  // namespace convoy::physics
