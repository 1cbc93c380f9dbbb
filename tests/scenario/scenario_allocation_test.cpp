// Hot-loop property: Disturbance::Evaluate allocates nothing. Global operator new/delete are
// replaced in this test binary by counting versions.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "convoy/scenario/scenario.hpp"

namespace {
std::atomic<long> g_allocations{0};

void* CountedAllocate(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}

void* CountedAllocateAligned(std::size_t size, std::align_val_t alignment) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t align = static_cast<std::size_t>(alignment);
  const std::size_t rounded = (size + align - 1) / align * align;
  if (void* p = std::aligned_alloc(align, rounded == 0 ? align : rounded)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t size) { return CountedAllocate(size); }
void* operator new[](std::size_t size) { return CountedAllocate(size); }
void* operator new(std::size_t size, std::align_val_t a) { return CountedAllocateAligned(size, a); }
void* operator new[](std::size_t size, std::align_val_t a) {
  return CountedAllocateAligned(size, a);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace convoy::scenario {
namespace {

TEST(ScenarioDisturbance, EvaluateAllocatesNothing) {
  const Scenario scenario =
      LoadScenario(std::filesystem::path(CONVOY_SCENARIO_DIR) / "paper-sim.pbtxt");
  const Disturbance& psi = scenario.Robot(2).disturbance;
  control::Vec3 sum = control::Vec3::Zero();
  const long before = g_allocations.load();
  for (int k = 0; k < 6000; ++k) sum += psi.Evaluate(0.01 * k);
  EXPECT_EQ(g_allocations.load() - before, 0);
  EXPECT_TRUE(sum.allFinite());
}

}  // namespace
}  // namespace convoy::scenario
