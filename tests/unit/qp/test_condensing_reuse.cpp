// The RTI fast path of CondensingSolver: the feedback solve after a presolving prepare() reuses
// the dense solver's active-set factor and still returns the solution of a cold solve, and
// OcpQpSolution::iterations reports the presolve's active-set changes with the feedback's.
#include <gtest/gtest.h>

#include <random>

#include "so3nmpc/qp/condensing_solver.hpp"
#include "test_ocp_support.hpp"

namespace so3nmpc::qp {
namespace {

using testing::maxDiff;
using testing::nmpcLikeQp;
using testing::nmpcLikeX0;

TEST(CondensingReuse, FeedbackReusesThePresolveFactorAndMatchesAColdSolve) {
  std::mt19937 rng(21);
  for (int N : {5, 10, 20}) {
    const OcpQp qp = nmpcLikeQp(N, rng, 1.5);
    CondensingSolver rti(qp.dims);
    CondensingSettings no_presolve;
    no_presolve.presolve_in_prepare = false;
    CondensingSolver cold(qp.dims, no_presolve);
    OcpQpSolution a(qp.dims), b(qp.dims);

    // First step: the presolve at x0 = 0 does all the active-set work from a cold start.
    const Eigen::VectorXd x0 = nmpcLikeX0(rng);
    rti.prepare(qp);
    const int presolve = rti.denseSolver().iterations();
    EXPECT_GT(presolve, 0) << N;
    ASSERT_EQ(rti.solve(x0, &a), QpStatus::kSolved);
    EXPECT_TRUE(rti.denseSolver().factorReused()) << N;
    EXPECT_EQ(a.iterations, presolve + rti.denseSolver().iterations()) << N;

    // Later steps: prepare() presolves at the last x0, the feedback solves at a nearby one.
    Eigen::VectorXd x = x0;
    for (int step = 0; step < 4; ++step) {
      x += 0.02 * nmpcLikeX0(rng);
      rti.prepare(qp);
      ASSERT_EQ(rti.solve(x, &a), QpStatus::kSolved);
      EXPECT_TRUE(rti.denseSolver().factorReused());
      cold.resetWarmStart();
      cold.prepare(qp);
      ASSERT_EQ(cold.solve(x, &b), QpStatus::kSolved);
      EXPECT_FALSE(cold.denseSolver().factorReused());
      EXPECT_LT(maxDiff(a.u, b.u), 1e-9) << "N " << N << " step " << step;
      EXPECT_LT(maxDiff(a.x, b.x), 1e-9);
      EXPECT_LT(maxDiff(a.lam_u, b.lam_u), 1e-7);
      EXPECT_LT(maxDiff(a.lam_g, b.lam_g), 1e-7);
      EXPECT_LT(maxDiff(a.pi, b.pi), 1e-7);
      EXPECT_NEAR(a.objective, b.objective, 1e-9 * (1.0 + std::abs(b.objective)));
    }
    // A second solve after the same prepare() does not report the presolve again.
    const int before = a.iterations;
    ASSERT_EQ(rti.solve(x, &a), QpStatus::kSolved);
    EXPECT_EQ(a.iterations, rti.denseSolver().iterations());
    EXPECT_EQ(a.iterations, 0);  // same x0: the active set is unchanged
    EXPECT_GE(before, a.iterations);
  }
}

}  // namespace
}  // namespace so3nmpc::qp
