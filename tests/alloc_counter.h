#pragma once
// Counting replacements of the global allocation functions (under clang's TSan, whose runtime
// is linked in with its own operator new, a malloc hook instead: it counts every allocation,
// malloc's too). Include in exactly one file of a test binary; set g_counting around the code
// that must not allocate and read g_allocations. With other threads that may allocate meanwhile
// (a network thread beside the loop), set g_counting_here on the thread that must not instead:
// only its allocations are counted.
#include <atomic>
#include <cstdlib>
#include <new>

// The replacements pair malloc with free throughout; GCC cannot see that across the inlined calls.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
thread_local bool g_counting_here = false;
inline bool counting() noexcept { return g_counting_here || g_counting.load(std::memory_order_relaxed); }
}  // namespace

#if defined(__has_feature)
#if __has_feature(thread_sanitizer) && defined(__clang__)
#define ARIADNE_ALLOC_COUNTER_HOOK 1
#endif
#endif

#ifdef ARIADNE_ALLOC_COUNTER_HOOK
#include <sanitizer/allocator_interface.h>
namespace {
void countAllocation(const volatile void*, std::size_t) {
  if (counting()) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
void countNothing(const volatile void*) {}
[[maybe_unused]] const int g_hooked = __sanitizer_install_malloc_and_free_hooks(countAllocation, countNothing);
}  // namespace
#else

// Counting replacements of the global allocation functions (this test binary only).
void* operator new(std::size_t n) {
  if (counting()) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
// The nothrow forms too (FCL's meshes use them): libstdc++'s own would call the ones above, but a
// sanitizer's allocator would take them itself and then see our free() as a mismatched delete.
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (counting()) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
#endif  // ARIADNE_ALLOC_COUNTER_HOOK
