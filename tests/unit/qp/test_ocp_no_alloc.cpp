// prepare() and solve() of both OcpQp solvers never touch the heap after construction
// (testing::AllocationGuard counts operator new and malloc, which Eigen uses directly).
#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <string>
#include <vector>

#include "so3nmpc/qp/ocp_qp_solver.hpp"
#include "test_ocp_support.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc::qp {
namespace {

using testing::nmpcLikeQp;
using testing::nmpcLikeX0;

class OcpNoAlloc : public ::testing::TestWithParam<std::string> {};

TEST_P(OcpNoAlloc, PrepareAndSolveDoNotAllocate) {
  if (!so3nmpc::testing::AllocationGuard::active()) {
    GTEST_SKIP() << "malloc counting is off under sanitizers";
  }
  std::mt19937 rng(1);
  for (int N : {5, 10}) {
    OcpQp qp = nmpcLikeQp(N, rng, 1.5);
    OcpQpSolution sol(qp.dims);
    auto solver = makeOcpQpSolver(GetParam(), qp.dims);
    solver->prepare(qp);  // first calls outside the guard are not needed, but show steady state
    ASSERT_EQ(solver->solve(nmpcLikeX0(rng), &sol), QpStatus::kSolved);
    std::vector<Eigen::VectorXd> x0s;
    for (int i = 0; i < 4; ++i) x0s.push_back(nmpcLikeX0(rng));
    const OcpQp other = nmpcLikeQp(N, rng, 1.0);  // new linearisation, copied in place below
    Eigen::VectorXd nan_x0 = x0s[1];
    nan_x0(0) = std::numeric_limits<double>::quiet_NaN();

    const so3nmpc::testing::AllocationGuard guard;
    for (int i = 0; i < 4; ++i) {
      if (i == 2) {
        // The NMPC overwrites the data in place between steps.
        for (int k = 0; k < N; ++k) {
          qp.A[k] = other.A[k];
          qp.B[k] = other.B[k];
          qp.q[k] = other.q[k];
        }
      }
      solver->prepare(qp);
      const QpStatus st = solver->solve(x0s[i], &sol);
      EXPECT_EQ(st, QpStatus::kSolved);
    }
    solver->resetWarmStart();
    solver->solve(x0s[0], &sol);
    EXPECT_EQ(solver->solve(nan_x0, &sol), QpStatus::kInvalidInput);
    EXPECT_EQ(guard.count(), 0u) << GetParam() << " N=" << N;
  }
}

TEST(OcpNoAllocCounter, SeesEigenAllocations) {
  if (!so3nmpc::testing::AllocationGuard::active()) {
    GTEST_SKIP() << "malloc counting is off under sanitizers";
  }
  const so3nmpc::testing::AllocationGuard guard;
  Eigen::VectorXd v(1000);
  v.setOnes();
  EXPECT_GE(guard.count(), 1u);  // the test above would be blind without this
  EXPECT_EQ(v.sum(), 1000.0);
}

INSTANTIATE_TEST_SUITE_P(BothSolvers, OcpNoAlloc, ::testing::Values("condensing", "riccati"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

}  // namespace
}  // namespace so3nmpc::qp
