// CondensingSolver specifics: the condensed QP equals one identified from forward simulations,
// the warm start saves iterations, presolve and repeated feedback solves are consistent.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "so3nmpc/qp/condensing_solver.hpp"
#include "so3nmpc/qp/ocp_qp_residuals.hpp"
#include "test_ocp_support.hpp"

namespace so3nmpc::qp {
namespace {

using testing::addConstraints;
using testing::makeDims;
using testing::maxDiff;
using testing::nmpcLikeQp;
using testing::nmpcLikeX0;
using testing::randn;
using testing::randomOcpQp;

/// Trajectory, cost and row values for stacked inputs U by plain simulation (no condensing).
struct Simulation {
  Simulation(const OcpQp& qp_in, const Eigen::VectorXd& x0_in) : qp(qp_in), x0(x0_in) {}
  OcpQpSolution run(const Eigen::VectorXd& U) const {
    OcpQpSolution s(qp.dims);
    s.x[0] = x0;
    for (int k = 0; k < qp.dims.N; ++k) {
      s.u[k] = U.segment(k * qp.dims.nu, qp.dims.nu);
      s.x[k + 1] = qp.A[k] * s.x[k] + qp.B[k] * s.u[k] + qp.b[k];
    }
    return s;
  }
  double cost(const Eigen::VectorXd& U) const { return objectiveValue(qp, run(U)); }
  Eigen::VectorXd rows(const Eigen::VectorXd& U) const {
    const OcpQpSolution s = run(U);
    Eigen::VectorXd g(qp.dims.ngTotal());
    int o = 0;
    for (int k = 0; k <= qp.dims.N; ++k) {
      Eigen::VectorXd gk = qp.C[k] * s.x[k];
      if (k < qp.dims.N) gk += qp.D[k] * s.u[k];
      g.segment(o, gk.size()) = gk;
      o += static_cast<int>(gk.size());
    }
    return g;
  }
  const OcpQp& qp;
  Eigen::VectorXd x0;
};

TEST(CondensingSolver, CondensedQpMatchesTheQuadraticIdentifiedBySimulation) {
  std::mt19937 rng(2);
  OcpQp qp = randomOcpQp(makeDims(5, 3, 2, 2, 1, 1), rng);
  addConstraints(&qp, 0.7, 1.3, 2.0, 0.5);
  qp.l1[2](1) = 0.0;  // one hard row
  const Eigen::VectorXd x0 = randn(3, 1, rng);
  CondensingSettings set;
  set.presolve_in_prepare = false;
  CondensingSolver solver(qp.dims, set);
  solver.prepare(qp);
  OcpQpSolution sol(qp.dims);
  ASSERT_EQ(solver.solve(x0, &sol), QpStatus::kSolved);
  const DenseQp& d = solver.denseQp();
  const int nU = 10, ns = qp.dims.ngTotal();
  ASSERT_EQ(d.nv(), nU + ns);
  ASSERT_EQ(d.nc(), 2 * ns);

  // J(U) = 1/2 U'HU + g'U + c exactly, so H and g follow from J at 0, e_i and e_i + e_j.
  const Simulation sim(qp, x0);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(nU);
  const double J0 = sim.cost(zero);
  Eigen::VectorXd Je(nU);
  for (int i = 0; i < nU; ++i) Je(i) = sim.cost(Eigen::VectorXd::Unit(nU, i));
  Eigen::MatrixXd H(nU, nU);
  for (int i = 0; i < nU; ++i) {
    for (int j = 0; j < nU; ++j) {
      H(i, j) = sim.cost(Eigen::VectorXd::Unit(nU, i) + Eigen::VectorXd::Unit(nU, j)) - Je(i) -
                Je(j) + J0;
    }
  }
  const Eigen::VectorXd g = Je - Eigen::VectorXd::Constant(nU, J0) - 0.5 * H.diagonal();
  EXPECT_LT((d.H.topLeftCorner(nU, nU) - H).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + H.norm()));
  EXPECT_LT((d.g.head(nU) - g).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + g.norm()));
  EXPECT_EQ(d.H.topRightCorner(nU, ns).cwiseAbs().maxCoeff(), 0.0);

  // Rows are affine in U: columns from unit inputs, offsets from U = 0.
  const Eigen::VectorXd g_at_0 = sim.rows(zero);
  for (int i = 0; i < nU; ++i) {
    const Eigen::VectorXd col = sim.rows(Eigen::VectorXd::Unit(nU, i)) - g_at_0;
    EXPECT_LT((d.A.block(0, i, ns, 1) - col).cwiseAbs().maxCoeff(), 1e-12) << "column " << i;
  }
  int o = 0;
  for (int k = 0; k <= qp.dims.N; ++k) {
    for (int j = 0; j < qp.dims.ng[k]; ++j, ++o) {
      const bool soft = qp.l1[k](j) > 0.0;
      EXPECT_NEAR(d.lbA(o), qp.lg[k](j) - g_at_0(o), 1e-12);
      EXPECT_EQ(d.A(o, nU + o), soft ? 1.0 : 0.0);
      EXPECT_EQ(d.ub(nU + o), soft ? testing::kInf : 0.0);  // a hard row's slack is fixed to 0
      if (soft) {
        EXPECT_NEAR(d.ubA(ns + o), qp.ug[k](j) - g_at_0(o), 1e-12);
        EXPECT_EQ(d.A(ns + o, nU + o), -1.0);
        EXPECT_EQ(d.H(nU + o, nU + o), qp.l2[k](j));
        EXPECT_EQ(d.g(nU + o), qp.l1[k](j));
      } else {
        EXPECT_NEAR(d.ubA(o), qp.ug[k](j) - g_at_0(o), 1e-12);
        EXPECT_EQ(d.A.row(ns + o).cwiseAbs().maxCoeff(), 0.0);
      }
    }
  }
  for (int k = 0; k < qp.dims.N; ++k) {
    EXPECT_EQ(d.lb.segment(2 * k, 2), qp.lbu[k]);
    EXPECT_EQ(d.ub.segment(2 * k, 2), qp.ubu[k]);
  }
}

TEST(CondensingSolver, WarmStartAfterASmallPerturbationTakesFewerIterations) {
  std::mt19937 rng(3);
  CondensingSettings set;
  set.presolve_in_prepare = false;  // count the feedback solve's own iterations
  int warm_total = 0, cold_total = 0;
  for (int trial = 0; trial < 5; ++trial) {
    const OcpQp qp = nmpcLikeQp(10, rng, 1.5);
    const Eigen::VectorXd x0 = nmpcLikeX0(rng);
    const Eigen::VectorXd x0_next = x0 + randn(12, 1, rng, 0.01);
    CondensingSolver solver(qp.dims, set);
    solver.prepare(qp);
    OcpQpSolution first(qp.dims), warm(qp.dims), cold(qp.dims);
    ASSERT_EQ(solver.solve(x0, &first), QpStatus::kSolved);
    ASSERT_EQ(solver.solve(x0_next, &warm), QpStatus::kSolved);
    solver.resetWarmStart();
    ASSERT_EQ(solver.solve(x0_next, &cold), QpStatus::kSolved);
    EXPECT_GT(cold.iterations, 5) << "trial " << trial << ": the problem must have active sets";
    EXPECT_LT(warm.iterations, cold.iterations) << "trial " << trial;
    EXPECT_LT(maxDiff(warm.u, cold.u), 1e-9);
    warm_total += warm.iterations;
    cold_total += cold.iterations;
  }
  EXPECT_LT(warm_total, cold_total / 3);
}

TEST(CondensingSolver, PresolveInPrepareChangesCostNotResult) {
  std::mt19937 rng(4);
  CondensingSettings without;
  without.presolve_in_prepare = false;
  for (int trial = 0; trial < 3; ++trial) {
    const OcpQp a = nmpcLikeQp(8, rng, 1.5), b = nmpcLikeQp(8, rng, 1.5);
    CondensingSolver with_presolve(a.dims), plain(a.dims, without);
    OcpQpSolution s1(a.dims), s2(a.dims);
    for (const OcpQp* qp : {&a, &b}) {  // second prepare: presolve at the previous x0
      const Eigen::VectorXd x0 = nmpcLikeX0(rng);
      with_presolve.prepare(*qp);
      plain.prepare(*qp);
      ASSERT_EQ(with_presolve.solve(x0, &s1), QpStatus::kSolved);
      ASSERT_EQ(plain.solve(x0, &s2), QpStatus::kSolved);
      EXPECT_LT(maxDiff(s1.u, s2.u), 1e-9);
      EXPECT_LT(maxDiff(s1.x, s2.x), 1e-9);
      EXPECT_NEAR(s1.objective, s2.objective, 1e-9 * (1.0 + std::abs(s1.objective)));
    }
  }
}

TEST(CondensingSolver, RepeatedFeedbackSolvesMatchAFreshSolver) {
  std::mt19937 rng(5);
  const OcpQp qp = nmpcLikeQp(10, rng, 1.5);
  CondensingSolver reused(qp.dims);
  reused.prepare(qp);
  for (int i = 0; i < 4; ++i) {
    const Eigen::VectorXd x0 = nmpcLikeX0(rng);
    CondensingSolver fresh(qp.dims);
    fresh.prepare(qp);
    OcpQpSolution a(qp.dims), b(qp.dims);
    ASSERT_EQ(reused.solve(x0, &a), QpStatus::kSolved);  // reuses the Hessian factor
    ASSERT_EQ(fresh.solve(x0, &b), QpStatus::kSolved);
    EXPECT_LT(maxDiff(a.u, b.u), 1e-9) << "solve " << i;
    EXPECT_LT(maxDiff(a.slack, b.slack), 1e-9) << "solve " << i;
  }
}

TEST(CondensingSolver, NewDataAfterPrepareIsCondensedAgain) {
  std::mt19937 rng(6);
  OcpQp qp = nmpcLikeQp(6, rng, 1.5);
  const Eigen::VectorXd x0 = nmpcLikeX0(rng);
  CondensingSolver solver(qp.dims);
  solver.prepare(qp);
  OcpQpSolution before(qp.dims), after(qp.dims);
  ASSERT_EQ(solver.solve(x0, &before), QpStatus::kSolved);
  for (auto& R : qp.R) R *= 4.0;  // the Hessian changes: the factor must not be reused
  solver.prepare(qp);
  ASSERT_EQ(solver.solve(x0, &after), QpStatus::kSolved);
  CondensingSolver fresh(qp.dims);
  fresh.prepare(qp);
  OcpQpSolution ref(qp.dims);
  ASSERT_EQ(fresh.solve(x0, &ref), QpStatus::kSolved);
  EXPECT_LT(maxDiff(after.u, ref.u), 1e-9);
  EXPECT_GT(maxDiff(after.u, before.u), 1e-3);
}

TEST(CondensingSolver, RejectsNegativeSlackTolerance) {
  CondensingSettings set;
  set.slack_tolerance = -1.0;
  EXPECT_THROW(CondensingSolver(makeDims(2, 2, 1, 0, 0), set), std::invalid_argument);
}

}  // namespace
}  // namespace so3nmpc::qp
