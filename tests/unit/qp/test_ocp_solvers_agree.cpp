// Both OcpQp solvers against each other and against two references built without condensing or
// Riccati code: a direct KKT solve (no inequalities) and the monolithic dense QP.
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <string>

#include "so3nmpc/qp/ocp_qp_residuals.hpp"
#include "so3nmpc/qp/ocp_qp_solver.hpp"
#include "test_ocp_support.hpp"

namespace so3nmpc::qp {
namespace {

using testing::addConstraints;
using testing::makeDims;
using testing::maxDiff;
using testing::Monolithic;
using testing::randn;
using testing::randomOcpQp;
using testing::solveKktDirect;

struct Size {
  int N, nx, nu, ng_stage, ng_terminal;
};

const Size kSizes[] = {{1, 3, 1, 1, 1}, {5, 4, 2, 2, 1}, {10, 12, 6, 3, 1}, {20, 6, 3, 3, 1}};

class OcpSolvers : public ::testing::TestWithParam<std::string> {
 protected:
  QpStatus run(const OcpQp& qp, const Eigen::VectorXd& x0, OcpQpSolution* sol) {
    auto solver = makeOcpQpSolver(GetParam(), qp.dims);
    solver->prepare(qp);
    return solver->solve(x0, sol);
  }
};

TEST_P(OcpSolvers, MatchDirectKktSolveWithoutInequalities) {
  std::mt19937 rng(11);
  for (const Size& s : kSizes) {
    for (int trial = 0; trial < 3; ++trial) {
      // Rows exist but are unbounded; bounds are infinite: only the equality QP remains.
      const OcpQp qp = randomOcpQp(makeDims(s.N, s.nx, s.nu, s.ng_stage, s.ng_terminal), rng);
      const Eigen::VectorXd x0 = randn(s.nx, 1, rng);
      const OcpQpSolution ref = solveKktDirect(qp, x0);
      OcpQpSolution sol(qp.dims);
      ASSERT_EQ(run(qp, x0, &sol), QpStatus::kSolved) << "N=" << s.N;
      const double scale = 1.0 + maxDiff(ref.u, OcpQpSolution(qp.dims).u);
      EXPECT_LT(maxDiff(sol.u, ref.u), 1e-7 * scale) << "N=" << s.N << " nx=" << s.nx;
      EXPECT_LT(maxDiff(sol.x, ref.x), 1e-7 * scale) << "N=" << s.N;
      EXPECT_LT(maxDiff(sol.pi, ref.pi), 1e-6 * scale) << "N=" << s.N;
      EXPECT_EQ(sol.max_slack, 0.0);
      EXPECT_EQ(sol.relaxed_rows, 0);
      EXPECT_NEAR(sol.objective, objectiveValue(qp, ref), 1e-7 * (1.0 + std::abs(sol.objective)));
    }
  }
}

TEST_P(OcpSolvers, LooseFiniteBoundsChangeNothing) {
  std::mt19937 rng(12);
  OcpQp qp = randomOcpQp(makeDims(8, 5, 2, 2, 1), rng);
  const Eigen::VectorXd x0 = randn(5, 1, rng);
  const OcpQpSolution ref = solveKktDirect(qp, x0);
  addConstraints(&qp, 1e3, 1e4, 0.0, 0.0);  // hard, finite and far away
  OcpQpSolution sol(qp.dims);
  ASSERT_EQ(run(qp, x0, &sol), QpStatus::kSolved);
  EXPECT_LT(maxDiff(sol.u, ref.u), 1e-6);
  EXPECT_LT(maxDiff(sol.x, ref.x), 1e-6);
  EXPECT_LT(maxDiff(sol.lam_u, OcpQpSolution(qp.dims).lam_u), 1e-6);  // all inactive
}

TEST_P(OcpSolvers, MatchMonolithicDenseQpWithActiveBoundsAndSoftRows) {
  std::mt19937 rng(21);
  int relaxed_total = 0, active_bounds_total = 0;
  for (const Size& s : kSizes) {
    for (int trial = 0; trial < 2; ++trial) {
      OcpQp qp = randomOcpQp(makeDims(s.N, s.nx, s.nu, s.ng_stage, s.ng_terminal), rng);
      // Half the rows soft with l1 + l2 penalties, half soft with pure l1, bounds tight.
      addConstraints(&qp, 0.3, 1.0, 2.0, 1.0);
      for (int k = 0; k <= s.N; k += 2) qp.l2[k].setZero();
      const Eigen::VectorXd x0 = 2.0 * randn(s.nx, 1, rng);
      const Monolithic mono(qp, x0);
      ASSERT_EQ(mono.status, QpStatus::kSolved) << mono.solver.message();
      OcpQpSolution sol(qp.dims);
      ASSERT_EQ(run(qp, x0, &sol), QpStatus::kSolved) << "N=" << s.N;
      EXPECT_LT(maxDiff(sol.u, mono.sol.u), 1e-6) << "N=" << s.N << " trial " << trial;
      EXPECT_LT(maxDiff(sol.x, mono.sol.x), 1e-6) << "N=" << s.N;
      EXPECT_LT(maxDiff(sol.slack, mono.sol.slack), 1e-6) << "N=" << s.N;
      const double f_mono = objectiveValue(qp, mono.sol);
      EXPECT_NEAR(sol.objective, f_mono, 1e-7 * (1.0 + std::abs(f_mono)));
      relaxed_total += sol.relaxed_rows;
      for (int k = 0; k < s.N; ++k) {
        active_bounds_total += static_cast<int>((sol.u[k].array().abs() > 0.3 - 1e-9).count());
      }
    }
  }
  // The comparison means something only if bounds were active and rows relaxed.
  EXPECT_GT(relaxed_total, 5);
  EXPECT_GT(active_bounds_total, 5);
}

TEST_P(OcpSolvers, KktResidualsAreSmall) {
  std::mt19937 rng(31);
  for (const Size& s : kSizes) {
    OcpQp qp = randomOcpQp(makeDims(s.N, s.nx, s.nu, s.ng_stage, s.ng_terminal), rng);
    addConstraints(&qp, 0.4, 1.5, 1.0, 0.5);
    // One hard row per stage (the first), the others soft.
    for (int k = 0; k <= s.N; ++k) {
      if (qp.dims.ng[k] > 0) qp.l1[k](0) = 0.0;
    }
    // Keep the hard rows satisfiable: widen them.
    for (int k = 0; k <= s.N; ++k) {
      if (qp.dims.ng[k] > 0) {
        qp.lg[k](0) = -50.0;
        qp.ug[k](0) = 50.0;
      }
    }
    const Eigen::VectorXd x0 = randn(s.nx, 1, rng);
    OcpQpSolution sol(qp.dims);
    ASSERT_EQ(run(qp, x0, &sol), QpStatus::kSolved);
    const OcpQpResiduals res = computeResiduals(qp, x0, sol);
    EXPECT_LT(res.dynamics, 1e-9) << "N=" << s.N;
    EXPECT_LT(res.stationarity, 1e-6) << "N=" << s.N;
    EXPECT_EQ(res.input_bounds, 0.0) << "N=" << s.N;
    EXPECT_LT(res.hard_rows, 1e-8) << "N=" << s.N;
    EXPECT_LT(res.slack_mismatch, 1e-12) << "N=" << s.N;
    EXPECT_LT(res.dual_feasibility, 1e-6) << "N=" << s.N;
    EXPECT_LT(res.complementarity, 1e-6) << "N=" << s.N;
  }
}

TEST(OcpSolversCrossCheck, CondensingAndRiccatiAgreeOnManyRandomProblems) {
  std::mt19937 rng(41);
  std::uniform_int_distribution<int> pickN(2, 15), pickNx(2, 8), pickNu(1, 4), pickNg(0, 3);
  for (int trial = 0; trial < 20; ++trial) {
    const int N = pickN(rng), nx = pickNx(rng), nu = pickNu(rng);
    OcpQp qp = randomOcpQp(makeDims(N, nx, nu, pickNg(rng), pickNg(rng), pickNg(rng)), rng);
    addConstraints(&qp, 0.5, 1.0, 1.5, trial % 2 ? 0.0 : 2.0);
    const Eigen::VectorXd x0 = 1.5 * randn(nx, 1, rng);
    auto cond = makeOcpQpSolver("condensing", qp.dims);
    auto ricc = makeOcpQpSolver("riccati", qp.dims);
    OcpQpSolution a(qp.dims), b(qp.dims);
    cond->prepare(qp);
    ricc->prepare(qp);
    ASSERT_EQ(cond->solve(x0, &a), QpStatus::kSolved) << "trial " << trial;
    ASSERT_EQ(ricc->solve(x0, &b), QpStatus::kSolved) << "trial " << trial;
    EXPECT_LT(maxDiff(a.u, b.u), 1e-6) << "trial " << trial;
    EXPECT_LT(maxDiff(a.x, b.x), 1e-6) << "trial " << trial;
    EXPECT_LT(maxDiff(a.slack, b.slack), 1e-6) << "trial " << trial;
    EXPECT_LT(maxDiff(a.pi, b.pi), 1e-5) << "trial " << trial;
    EXPECT_LT(maxDiff(a.lam_u, b.lam_u), 1e-5) << "trial " << trial;
    EXPECT_LT(maxDiff(a.lam_g, b.lam_g), 1e-5) << "trial " << trial;
    EXPECT_NEAR(a.objective, b.objective, 1e-7 * (1.0 + std::abs(a.objective)));
    EXPECT_EQ(a.relaxed_rows, b.relaxed_rows) << "trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(BothSolvers, OcpSolvers, ::testing::Values("condensing", "riccati"),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

}  // namespace
}  // namespace so3nmpc::qp
