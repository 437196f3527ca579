// Counting replacement of the global operator new, for tests that prove "no allocation in the
// time loop" and "a scene allocates only what it names". Include in exactly one translation
// unit of a test executable.
//
// Under AddressSanitizer the sanitizer owns operator new/delete (replacing them mixes its
// allocator with malloc and aborts with alloc-dealloc-mismatch), so there the replacement is
// left out and alloc_counting() is false: tests then skip their counting checks with a
// warning. The Release suite runs them.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define CAPSIM_ALLOC_COUNTING 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CAPSIM_ALLOC_COUNTING 0
#endif
#endif
#ifndef CAPSIM_ALLOC_COUNTING
#define CAPSIM_ALLOC_COUNTING 1
#endif

namespace capsim::test {
inline std::atomic<std::size_t> g_alloc_bytes{0}, g_alloc_calls{0};
inline std::atomic<bool> g_alloc_enabled{true};
constexpr bool alloc_counting() {
  return CAPSIM_ALLOC_COUNTING != 0;
}
} // namespace capsim::test

#if CAPSIM_ALLOC_COUNTING
void* operator new(std::size_t n) {
  if (capsim::test::g_alloc_enabled.load(std::memory_order_relaxed)) {
    capsim::test::g_alloc_bytes += n;
    ++capsim::test::g_alloc_calls;
  }
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
#endif
