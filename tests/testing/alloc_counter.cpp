#include "testing/alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

// Eigen's dynamic matrices allocate through std::malloc, not operator new, so both are counted:
// malloc/calloc/realloc are interposed (forwarding to glibc's own entry points) and operator new
// goes through malloc. Under AddressSanitizer, which owns malloc, only operator new is counted.
#if defined(__SANITIZE_ADDRESS__)
#define SO3NMPC_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SO3NMPC_COUNT_MALLOC 0
#endif
#endif
#ifndef SO3NMPC_COUNT_MALLOC
#define SO3NMPC_COUNT_MALLOC 1
#endif

namespace {
std::atomic<std::size_t> g_allocations{0};
}  // namespace

namespace so3nmpc::testing {
std::size_t allocationCount() { return g_allocations.load(std::memory_order_relaxed); }
bool countsMalloc() { return SO3NMPC_COUNT_MALLOC != 0; }
}  // namespace so3nmpc::testing

#if SO3NMPC_COUNT_MALLOC
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);

extern "C" void* malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t n, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* p, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
#endif

namespace {
void* newImpl(std::size_t n) {
#if !SO3NMPC_COUNT_MALLOC
  g_allocations.fetch_add(1, std::memory_order_relaxed);
#endif
  if (n == 0) n = 1;
  if (void* p = std::malloc(n)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return newImpl(n); }
void* operator new[](std::size_t n) { return newImpl(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try { return newImpl(n); } catch (...) { return nullptr; }
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  try { return newImpl(n); } catch (...) { return nullptr; }
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
