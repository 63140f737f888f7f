#pragma once
// Counts calls to malloc/calloc/realloc, which testing/alloc_counter.hpp (global operator new)
// does not see: Eigen's dynamic matrices allocate with std::malloc. glibc allows an executable to
// replace these functions; ours forward to glibc's own implementation, so memory from either
// path can be freed by either.
//
// Defines the replacements: include this header in exactly one translation unit of a test
// executable (every tests/unit/<module>/test_*.cpp is its own executable).
#include <atomic>
#include <cstddef>

extern "C" {
void* __libc_malloc(std::size_t n);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t n);
void __libc_free(void* p);
}

namespace so3nmpc::testing {
inline std::atomic<std::size_t> g_malloc_calls{0};

/// Counts malloc-family calls between construction and count().
class MallocGuard {
 public:
  MallocGuard() : start_(g_malloc_calls.load()) {}
  std::size_t count() const { return g_malloc_calls.load() - start_; }

 private:
  std::size_t start_;
};
}  // namespace so3nmpc::testing

extern "C" {
void* malloc(std::size_t n) {
  so3nmpc::testing::g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  so3nmpc::testing::g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  so3nmpc::testing::g_malloc_calls.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
}
