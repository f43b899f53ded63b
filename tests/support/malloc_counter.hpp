#pragma once
// Counts heap allocations in a test binary by wrapping glibc's malloc, calloc
// and realloc: Eigen's aligned allocations and operator new both end there.
// Include it in exactly one source file of a test binary (it defines the
// wrappers). Sanitizers interpose malloc themselves, so under them
// AG_COUNT_MALLOC is 0 and the tests that need the count skip.
#include <atomic>
#include <cstddef>

#if defined(__SANITIZE_ADDRESS__)
#define AG_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
#define AG_COUNT_MALLOC 0
#endif
#endif
#if !defined(AG_COUNT_MALLOC) && defined(__GLIBC__)
#define AG_COUNT_MALLOC 1
#endif
#if !defined(AG_COUNT_MALLOC)
#define AG_COUNT_MALLOC 0
#endif

namespace ag::test {
inline std::atomic<long> malloc_count{0};
// Allocations so far; compare two readings around the code under test.
inline long mallocs() { return malloc_count.load(std::memory_order_relaxed); }
}  // namespace ag::test

#if AG_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  ag::test::malloc_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  ag::test::malloc_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  ag::test::malloc_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
}
#endif
