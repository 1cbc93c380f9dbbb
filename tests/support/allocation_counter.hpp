#pragma once
// Counting global operator new/delete for the hot-loop "allocates nothing" properties. Linking
// the convoy_test_allocation_counter object library into a test binary replaces the global
// allocation functions of that binary with counting ones.
#include <cstddef>

namespace convoy::testing {

// Allocations (operator new, any form) made by this process so far.
long AllocationCount();
// Counts one allocation made by another allocator (e.g. a hook on Bullet's btAlignedAlloc).
void CountAllocation();

// Allocations made by `body`, counted around it.
template <class Body>
long AllocationsIn(Body&& body) {
  const long before = AllocationCount();
  body();
  return AllocationCount() - before;
}

}  // namespace convoy::testing
