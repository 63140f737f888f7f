#pragma once
// The shared counter (tests/testing/alloc_counter.hpp) now counts malloc as well as operator new;
// this name is kept for the QP tests that were written against a local malloc counter.
#include "testing/alloc_counter.hpp"

namespace so3nmpc::qp::testing {
using MallocGuard = so3nmpc::testing::AllocationGuard;
}  // namespace so3nmpc::qp::testing
