// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Counts global heap allocations, so a test can show that a real-time step
// allocates nothing. Linking tests/support replaces the global operator new, except
// in the AddressSanitizer build, where the count stays 0 (that build checks memory
// errors; the normal build checks allocations).
#include <cstddef>

namespace tsm::test {

std::size_t allocation_count();

// Allocations made while running `f`.
template <class F>
std::size_t allocations_during(F&& f) {
  const std::size_t before = allocation_count();
  f();
  return allocation_count() - before;
}

}  // namespace tsm::test
