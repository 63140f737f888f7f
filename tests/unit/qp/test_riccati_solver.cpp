// RiccatiSolver specifics: exact Newton on equality-only problems, bounded iteration counts,
// warm start consistency, settings validation, non-convex data.
#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <string>

#include "so3nmpc/qp/ocp_qp_residuals.hpp"
#include "so3nmpc/qp/riccati_solver.hpp"
#include "test_ocp_support.hpp"

namespace so3nmpc::qp {
namespace {

using testing::makeDims;
using testing::maxDiff;
using testing::nmpcLikeQp;
using testing::nmpcLikeX0;
using testing::randn;
using testing::randomOcpQp;
using testing::solveKktDirect;

TEST(RiccatiSolver, EqualityOnlyProblemTakesOneNewtonStep) {
  std::mt19937 rng(1);
  const OcpQp qp = randomOcpQp(makeDims(12, 6, 3, 0, 0), rng);
  const Eigen::VectorXd x0 = randn(6, 1, rng);
  RiccatiSolver solver(qp.dims);
  solver.prepare(qp);
  OcpQpSolution sol(qp.dims);
  ASSERT_EQ(solver.solve(x0, &sol), QpStatus::kSolved);
  EXPECT_EQ(sol.iterations, 1);  // the Riccati recursion solves the KKT system exactly
  EXPECT_LT(maxDiff(sol.u, solveKktDirect(qp, x0).u), 1e-9);
}

TEST(RiccatiSolver, IterationCountStaysSmallOnNmpcLikeProblems) {
  std::mt19937 rng(2);
  for (int N : {5, 10, 20, 40}) {
    for (int trial = 0; trial < 3; ++trial) {
      const OcpQp qp = nmpcLikeQp(N, rng, 1.5);
      RiccatiSolver solver(qp.dims);
      solver.prepare(qp);
      OcpQpSolution sol(qp.dims);
      ASSERT_EQ(solver.solve(nmpcLikeX0(rng), &sol), QpStatus::kSolved) << "N=" << N;
      // Mehrotra's method: iterations barely grow with the horizon.
      EXPECT_LE(sol.iterations, 25) << "N=" << N;
    }
  }
}

TEST(RiccatiSolver, WarmStartGivesTheSameSolutionInFewerIterations) {
  std::mt19937 rng(3);
  RiccatiSettings warm_set;
  warm_set.warm_start = true;
  int warm_total = 0, cold_total = 0;
  for (int trial = 0; trial < 5; ++trial) {
    const OcpQp qp = nmpcLikeQp(10, rng, 1.5);
    const Eigen::VectorXd x0 = nmpcLikeX0(rng);
    const Eigen::VectorXd x0_next = x0 + randn(12, 1, rng, 0.01);
    RiccatiSolver warm(qp.dims, warm_set), cold(qp.dims);
    warm.prepare(qp);
    cold.prepare(qp);
    OcpQpSolution a(qp.dims), b(qp.dims);
    ASSERT_EQ(warm.solve(x0, &a), QpStatus::kSolved);
    ASSERT_EQ(warm.solve(x0_next, &a), QpStatus::kSolved);
    ASSERT_EQ(cold.solve(x0_next, &b), QpStatus::kSolved);
    EXPECT_LT(maxDiff(a.u, b.u), 1e-6) << "trial " << trial;
    warm_total += a.iterations;
    cold_total += b.iterations;
    // resetWarmStart() makes the warm solver start cold again: same iterations as cold.
    warm.resetWarmStart();
    ASSERT_EQ(warm.solve(x0_next, &a), QpStatus::kSolved);
    EXPECT_EQ(a.iterations, b.iterations);
  }
  EXPECT_LT(warm_total, cold_total);
}

TEST(RiccatiSolver, IndefiniteInputHessianIsInvalidInput) {
  std::mt19937 rng(4);
  OcpQp qp = randomOcpQp(makeDims(4, 3, 2, 0, 0), rng);
  qp.R[2] = -Eigen::MatrixXd::Identity(2, 2) * 50.0;
  RiccatiSolver solver(qp.dims);
  solver.prepare(qp);
  OcpQpSolution sol(qp.dims);
  EXPECT_EQ(solver.solve(randn(3, 1, rng), &sol), QpStatus::kInvalidInput);
}

TEST(RiccatiSolver, IterationLimitIsReportedWithABoundedIterate) {
  std::mt19937 rng(5);
  const OcpQp qp = nmpcLikeQp(10, rng, 1.0);
  RiccatiSettings set;
  set.max_iterations = 2;
  RiccatiSolver solver(qp.dims, set);
  solver.prepare(qp);
  OcpQpSolution sol(qp.dims);
  EXPECT_EQ(solver.solve(nmpcLikeX0(rng), &sol), QpStatus::kIterationLimit);
  EXPECT_EQ(sol.iterations, 2);
  for (int k = 0; k < 10; ++k) {
    EXPECT_TRUE(((sol.u[k] - qp.lbu[k]).array() >= 0.0).all());
    EXPECT_TRUE(((qp.ubu[k] - sol.u[k]).array() >= 0.0).all());
  }
}

TEST(RiccatiSolver, SettingsAreValidatedByName) {
  const OcpQpDims d = makeDims(3, 2, 1, 0, 0);
  auto message = [&](RiccatiSettings s) {
    try {
      RiccatiSolver solver(d, s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  RiccatiSettings s;
  s.step_fraction = 1.0;
  EXPECT_NE(message(s).find("step_fraction"), std::string::npos);
  s = RiccatiSettings{};
  s.max_iterations = 0;
  EXPECT_NE(message(s).find("max_iterations"), std::string::npos);
  s = RiccatiSettings{};
  s.tol_stationarity = 0.0;
  EXPECT_NE(message(s).find("tol_stationarity"), std::string::npos);
}

}  // namespace
}  // namespace so3nmpc::qp
