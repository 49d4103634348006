// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Counts global heap allocations, so a test can show that a real-time step
// allocates nothing. Linking tests/support replaces the global operator new, except
// in the AddressSanitizer build, where the count stays 0 (that build checks memory
// errors; the normal build checks allocations).
#include <cstddef>
#include <cstdio>

namespace tsm::test {

std::size_t allocation_count();

// Whether allocations are counted (not under AddressSanitizer). An allocation test
// begins with TSM_REQUIRE_ALLOCATION_COUNTING: where nothing is counted it says so
// and ends (ctest reports the test as skipped there: tests/CMakeLists.txt, [alloc]).
bool counting_allocations();
#define TSM_REQUIRE_ALLOCATION_COUNTING()                                                           \
  do {                                                                                           \
    if (!tsm::test::counting_allocations()) {                                                    \
      std::puts("tsm: skipped: allocations are not counted under AddressSanitizer");             \
      return;                                                                                    \
    }                                                                                            \
  } while (false)

// Allocations made while running `f`.
template <class F>
std::size_t allocations_during(F&& f) {
  const std::size_t before = allocation_count();
  f();
  return allocation_count() - before;
}

}  // namespace tsm::test
