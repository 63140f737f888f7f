#pragma once
// Counts global heap allocations so a test can prove a code path allocates nothing.
// The counting operator new lives in alloc_counter.cpp and is linked into every test.
#include <cstddef>

namespace so3nmpc::testing {

/// Heap allocations (malloc, calloc, realloc and operator new) since the process started.
std::size_t allocationCount();

/// False under AddressSanitizer, where only operator new (not Eigen's malloc) is counted.
bool countsMalloc();

/// Counts allocations between construction and `count()`.
class AllocationGuard {
 public:
  static bool active() { return countsMalloc(); }
  AllocationGuard() : start_(allocationCount()) {}
  std::size_t count() const { return allocationCount() - start_; }

 private:
  std::size_t start_;
};

}  // namespace so3nmpc::testing
