// SPDX-License-Identifier: BSD-3-Clause
#include "support/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<std::size_t> g_allocations{0};
}

// Under AddressSanitizer the replacement would mix ASan's allocator with malloc/free
// (ASan reports alloc-dealloc-mismatch): the sanitizer build checks memory errors,
// the normal build checks allocations.
#if !defined(__SANITIZE_ADDRESS__)
#define TSM_COUNT_ALLOCATIONS 1
#endif

namespace tsm::test {
std::size_t allocation_count() { return g_allocations.load(); }
#ifdef TSM_COUNT_ALLOCATIONS
bool counting_allocations() { return true; }
#else
bool counting_allocations() { return false; }
#endif
}  // namespace tsm::test
#ifdef TSM_COUNT_ALLOCATIONS

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#endif
