// Soft-row semantics of both OcpQp solvers: unsatisfiable soft rows are relaxed (and reported),
// hard input bounds never move, infeasible hard sets are reported.
#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <string>

#include "so3nmpc/qp/ocp_qp_residuals.hpp"
#include "so3nmpc/qp/ocp_qp_solver.hpp"
#include "test_ocp_support.hpp"

namespace so3nmpc::qp {
namespace {

using testing::makeDims;
using testing::maxDiff;
using testing::Monolithic;
using testing::nmpcLikeQp;
using testing::nmpcLikeX0;
using testing::randn;
using testing::randomOcpQp;

class OcpSoftRows : public ::testing::TestWithParam<std::string> {};

/// A terminal target row the bounded inputs cannot reach.
OcpQp unreachableTerminalRow(std::mt19937& rng, double l1, double l2) {
  OcpQp qp = randomOcpQp(makeDims(6, 4, 2, 0, 1), rng);
  for (int k = 0; k < 6; ++k) {
    qp.lbu[k].setConstant(-0.1);
    qp.ubu[k].setConstant(0.1);
  }
  qp.C[6].setZero();
  qp.C[6](0, 0) = 1.0;
  qp.lg[6](0) = 100.0;
  qp.ug[6](0) = 101.0;
  qp.l1[6](0) = l1;
  qp.l2[6](0) = l2;
  return qp;
}

TEST_P(OcpSoftRows, UnsatisfiableSoftRowIsRelaxedAndReported) {
  std::mt19937 rng(5);
  for (double l2 : {0.0, 3.0}) {
    const OcpQp qp = unreachableTerminalRow(rng, 4.0, l2);
    const Eigen::VectorXd x0 = randn(4, 1, rng);
    auto solver = makeOcpQpSolver(GetParam(), qp.dims);
    solver->prepare(qp);
    OcpQpSolution sol(qp.dims);
    ASSERT_EQ(solver->solve(x0, &sol), QpStatus::kSolved) << "l2=" << l2;
    const double violation = 100.0 - sol.x[6](0);
    EXPECT_GT(violation, 50.0);
    EXPECT_NEAR(sol.slack[6](0), violation, 1e-12);
    EXPECT_EQ(sol.max_slack, sol.slack[6](0));
    EXPECT_EQ(sol.relaxed_rows, 1);
    // Relaxed row: its multiplier sits at the marginal penalty l1 + l2 s.
    EXPECT_NEAR(sol.lam_g[6](0), 4.0 + l2 * sol.slack[6](0), 1e-5 * (1.0 + l2 * violation));
    for (int k = 0; k < 6; ++k) {
      EXPECT_GE(sol.u[k].minCoeff(), -0.1) << "k=" << k;
      EXPECT_LE(sol.u[k].maxCoeff(), 0.1) << "k=" << k;
    }
    // Pushing towards the row as hard as the bounds allow: every input on a bound.
    int on_bound = 0;
    for (int k = 0; k < 6; ++k) on_bound += (sol.u[k].array().abs() > 0.1 - 1e-8).count();
    EXPECT_GT(on_bound, 0);
    EXPECT_LT(computeResiduals(qp, x0, sol).max(), 1e-5);
  }
}

TEST_P(OcpSoftRows, NmpcLikeRateLimitsRelaxOnlyWhatTheyMust) {
  std::mt19937 rng(6);
  for (int trial = 0; trial < 3; ++trial) {
    OcpQp qp = nmpcLikeQp(10, rng, 1.0);
    Eigen::VectorXd x0 = nmpcLikeX0(rng);
    x0(9) = 6.0;  // far above the 1 rad/s limit: the first stages cannot comply
    auto solver = makeOcpQpSolver(GetParam(), qp.dims);
    solver->prepare(qp);
    OcpQpSolution sol(qp.dims);
    ASSERT_EQ(solver->solve(x0, &sol), QpStatus::kSolved);
    EXPECT_GT(sol.relaxed_rows, 0);
    EXPECT_GT(sol.slack[1](0), 1.0);
    for (int k = 0; k < 10; ++k) {
      EXPECT_TRUE(((sol.u[k] - qp.lbu[k]).array() >= 0.0).all()) << "k=" << k;
      EXPECT_TRUE(((qp.ubu[k] - sol.u[k]).array() >= 0.0).all()) << "k=" << k;
    }
    const Monolithic mono(qp, x0);
    ASSERT_EQ(mono.status, QpStatus::kSolved);
    EXPECT_LT(maxDiff(sol.u, mono.sol.u), 1e-6);
    EXPECT_LT(maxDiff(sol.slack, mono.sol.slack), 1e-6);
  }
}

TEST_P(OcpSoftRows, SatisfiableRowsAreNotRelaxed) {
  std::mt19937 rng(7);
  OcpQp qp = nmpcLikeQp(10, rng, 50.0);  // limits far from anything reachable
  qp.lg[10](3) = -50.0;
  qp.ug[10](3) = 50.0;
  const Eigen::VectorXd x0 = nmpcLikeX0(rng);
  auto solver = makeOcpQpSolver(GetParam(), qp.dims);
  solver->prepare(qp);
  OcpQpSolution sol(qp.dims);
  ASSERT_EQ(solver->solve(x0, &sol), QpStatus::kSolved);
  EXPECT_EQ(sol.relaxed_rows, 0);
  EXPECT_EQ(sol.max_slack, 0.0);
}

TEST(OcpSoftRowsCondensing, InfeasibleHardRowIsReported) {
  std::mt19937 rng(8);
  const OcpQp qp = unreachableTerminalRow(rng, 0.0, 0.0);  // l1 = 0: hard
  auto solver = makeOcpQpSolver("condensing", qp.dims);
  solver->prepare(qp);
  OcpQpSolution sol(qp.dims);
  EXPECT_EQ(solver->solve(randn(4, 1, rng), &sol), QpStatus::kInfeasible);
}

TEST(OcpSoftRowsRiccati, InfeasibleHardRowIsReportedAndOutputStaysBounded) {
  std::mt19937 rng(8);
  const OcpQp qp = unreachableTerminalRow(rng, 0.0, 0.0);
  auto solver = makeOcpQpSolver("riccati", qp.dims);
  solver->prepare(qp);
  OcpQpSolution sol(qp.dims);
  EXPECT_EQ(solver->solve(randn(4, 1, rng), &sol), QpStatus::kInfeasible);
  for (int k = 0; k < 6; ++k) {
    ASSERT_TRUE(sol.u[k].allFinite());
    EXPECT_LE(sol.u[k].cwiseAbs().maxCoeff(), 0.1);
  }
}

TEST_P(OcpSoftRows, CrossingHardBoundsAreInfeasible) {
  std::mt19937 rng(9);
  OcpQp qp = randomOcpQp(makeDims(4, 3, 2, 1, 1), rng);
  qp.lbu[2](1) = 1.0;
  qp.ubu[2](1) = 0.5;
  auto solver = makeOcpQpSolver(GetParam(), qp.dims);
  solver->prepare(qp);
  OcpQpSolution sol(qp.dims);
  EXPECT_EQ(solver->solve(randn(3, 1, rng), &sol), QpStatus::kInfeasible);
  qp.lbu[2](1) = -1.0;
  qp.lg[3](0) = 2.0;  // hard row with lg > ug
  qp.ug[3](0) = 1.0;
  solver->prepare(qp);
  EXPECT_EQ(solver->solve(randn(3, 1, rng), &sol), QpStatus::kInfeasible);
}

TEST_P(OcpSoftRows, InvalidInputIsReportedAndRecoveredFrom) {
  std::mt19937 rng(10);
  OcpQp qp = randomOcpQp(makeDims(5, 3, 2, 1, 1), rng);
  testing::addConstraints(&qp, 0.5, 1.0, 1.0, 1.0);
  auto solver = makeOcpQpSolver(GetParam(), qp.dims);
  OcpQpSolution sol(qp.dims);
  Eigen::VectorXd x0 = randn(3, 1, rng);
  EXPECT_EQ(solver->solve(x0, &sol), QpStatus::kInvalidInput) << "solve before prepare";
  solver->prepare(qp);
  Eigen::VectorXd bad = x0;
  bad(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver->solve(bad, &sol), QpStatus::kInvalidInput);
  EXPECT_EQ(sol.status, QpStatus::kInvalidInput);
  bad(1) = testing::kInf;
  EXPECT_EQ(solver->solve(bad, &sol), QpStatus::kInvalidInput);
  EXPECT_EQ(solver->solve(Eigen::VectorXd::Zero(4), &sol), QpStatus::kInvalidInput);
  OcpQpSolution wrong(makeDims(6, 3, 2, 1, 1));
  EXPECT_EQ(solver->solve(x0, &wrong), QpStatus::kInvalidInput);
  EXPECT_EQ(solver->solve(x0, nullptr), QpStatus::kInvalidInput);

  // Bad data: NaN in a matrix, inf in a gradient, a negative penalty, NaN in a bound.
  auto expectInvalid = [&](OcpQp broken, const char* what) {
    solver->prepare(broken);
    EXPECT_EQ(solver->solve(x0, &sol), QpStatus::kInvalidInput) << what;
  };
  OcpQp b1 = qp;
  b1.Q[2](1, 1) = std::numeric_limits<double>::quiet_NaN();
  expectInvalid(b1, "NaN in Q");
  OcpQp b2 = qp;
  b2.r[1](0) = testing::kInf;
  expectInvalid(b2, "inf in r");
  OcpQp b3 = qp;
  b3.l1[3](0) = -1.0;
  expectInvalid(b3, "negative l1");
  OcpQp b4 = qp;
  b4.lbu[0](0) = std::numeric_limits<double>::quiet_NaN();
  expectInvalid(b4, "NaN lbu");
  OcpQp b5 = qp;
  b5.A[4](0, 2) = -testing::kInf;
  expectInvalid(b5, "inf in A");

  // Back to good data: solved again.
  solver->prepare(qp);
  EXPECT_EQ(solver->solve(x0, &sol), QpStatus::kSolved);
  EXPECT_TRUE(sol.u[0].allFinite());
}

INSTANTIATE_TEST_SUITE_P(BothSolvers, OcpSoftRows, ::testing::Values("condensing", "riccati"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

}  // namespace
}  // namespace so3nmpc::qp
