// The fast paths of DenseQpSolver: the active-set factor carried over by
// DenseQpReuse::kHessianAndConstraints (same solution and multipliers as a cold solve, active-set
// changes still handled, refused when the active set no longer fits, bounded reuse chains, no
// heap) and the factorisation of a Hessian with an uncoupled diagonal tail (a condensed QP's
// slack variables), checked against the same QP with its variables permuted.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "so3nmpc/qp/dense_qp_solver.hpp"
#include "testing/alloc_counter.hpp"

namespace {

using so3nmpc::qp::DenseQp;
using so3nmpc::qp::DenseQpReuse;
using so3nmpc::qp::DenseQpSolver;
using so3nmpc::qp::QpStatus;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Strictly convex QP shaped like a condensed NMPC QP: nu coupled inputs with box bounds, ns
/// uncoupled slack variables (diagonal H, positive linear term, s >= 0) and two rows per slack,
/// a u + s >= lo and a u - s <= hi. Rows are violated at u = 0 often enough to need slacks.
DenseQp slackQp(int nu, int ns, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  const int nv = nu + ns;
  DenseQp qp(nv, 2 * ns);
  Eigen::MatrixXd M(nu, nu);
  for (int j = 0; j < nu; ++j) {
    for (int i = 0; i < nu; ++i) M(i, j) = normal(rng);
  }
  const Eigen::MatrixXd Huu = M.transpose() * M / nu + 0.2 * Eigen::MatrixXd::Identity(nu, nu);
  qp.H.topLeftCorner(nu, nu) = 0.5 * (Huu + Huu.transpose());
  for (int i = 0; i < nu; ++i) {
    qp.g[i] = 2.0 * normal(rng);
    qp.lb[i] = -1.0 - 0.5 * std::abs(normal(rng));
    qp.ub[i] = 1.0 + 0.5 * std::abs(normal(rng));
  }
  for (int i = 0; i < ns; ++i) {
    qp.H(nu + i, nu + i) = 0.5 + std::abs(normal(rng));
    qp.g[nu + i] = 1.0 + std::abs(normal(rng));
    qp.lb[nu + i] = 0.0;
    for (int j = 0; j < nu; ++j) qp.A(i, j) = qp.A(ns + i, j) = normal(rng);
    qp.A(i, nu + i) = 1.0;
    qp.A(ns + i, nu + i) = -1.0;
    const double centre = 0.3 * normal(rng);
    qp.lbA[i] = centre - 0.8;
    qp.ubA[ns + i] = centre + 0.8;
  }
  return qp;
}

/// Moves g and the row bounds, as a new measured state does between two RTI steps.
void perturb(DenseQp* qp, double size, std::mt19937& rng) {
  std::normal_distribution<double> normal;
  const int ns = qp->nc() / 2;
  for (int i = 0; i < qp->nv() - ns; ++i) qp->g[i] += size * normal(rng);
  for (int i = 0; i < ns; ++i) {
    const double shift = size * normal(rng);
    qp->lbA[i] += shift;
    qp->ubA[ns + i] += shift;
  }
}

double maxDiff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).lpNorm<Eigen::Infinity>();
}

void expectSameSolution(const DenseQpSolver& a, const DenseQpSolver& b, double tol) {
  EXPECT_LT(maxDiff(a.x(), b.x()), tol);
  EXPECT_LT(maxDiff(a.yBounds(), b.yBounds()),
            tol * std::max(1.0, b.yBounds().lpNorm<Eigen::Infinity>()));
  EXPECT_LT(maxDiff(a.yConstraints(), b.yConstraints()),
            tol * std::max(1.0, b.yConstraints().lpNorm<Eigen::Infinity>()));
  EXPECT_NEAR(a.objective(), b.objective(), tol * (1.0 + std::abs(b.objective())));
}

TEST(DenseQpReuse, UnchangedActiveSetReusesTheFactorAndMatchesAColdSolve) {
  std::mt19937 rng(3);
  DenseQp qp = slackQp(40, 25, rng);
  DenseQpSolver warm(qp.nv(), qp.nc());
  ASSERT_EQ(warm.solve(qp), QpStatus::kSolved) << warm.message();
  ASSERT_GT(warm.activeSetSize(), 20);  // the slack bounds of the satisfied rows at least
  EXPECT_FALSE(warm.factorReused());

  perturb(&qp, 1e-7, rng);  // too small to change the active set
  ASSERT_EQ(warm.solve(qp, DenseQpReuse::kHessianAndConstraints), QpStatus::kSolved);
  EXPECT_TRUE(warm.factorReused());
  EXPECT_EQ(warm.iterations(), 0);
  DenseQpSolver cold(qp.nv(), qp.nc());
  ASSERT_EQ(cold.solve(qp), QpStatus::kSolved);
  EXPECT_EQ(warm.activeSetSize(), cold.activeSetSize());
  expectSameSolution(warm, cold, 1e-9);
  const auto kkt = warm.kkt(qp);
  EXPECT_LT(kkt.stationarity, 1e-9);
  EXPECT_LT(kkt.primal, 1e-9);
}

TEST(DenseQpReuse, ActiveSetChangesFromTheReusedFactorAreHandled) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    DenseQp qp = slackQp(30, 20, rng);
    DenseQpSolver warm(qp.nv(), qp.nc());
    ASSERT_EQ(warm.solve(qp), QpStatus::kSolved) << warm.message();
    int changes = 0;
    for (int step = 0; step < 6; ++step) {
      perturb(&qp, 0.3, rng);
      ASSERT_EQ(warm.solve(qp, DenseQpReuse::kHessianAndConstraints), QpStatus::kSolved)
          << warm.message();
      EXPECT_TRUE(warm.factorReused());
      changes += warm.iterations();
      DenseQpSolver cold(qp.nv(), qp.nc());
      ASSERT_EQ(cold.solve(qp), QpStatus::kSolved);
      expectSameSolution(warm, cold, 1e-9);
    }
    EXPECT_GT(changes, 0) << "the perturbations should move the active set";
  }
}

TEST(DenseQpReuse, FactorIsNotReusedWhenTheActiveSetNoLongerFits) {
  std::mt19937 rng(7);
  DenseQp qp = slackQp(20, 10, rng);
  DenseQpSolver s(qp.nv(), qp.nc());
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  // An active slack bound s_i >= 0 loses its side: the old factor contains a missing constraint.
  int active_slack = -1;
  for (int i = 20; i < qp.nv(); ++i) {
    if (s.yBounds()[i] != 0.0) active_slack = i;
  }
  ASSERT_GE(active_slack, 0);
  DenseQp changed = qp;
  changed.lb[active_slack] = -kInf;
  ASSERT_EQ(s.solve(changed, DenseQpReuse::kHessianAndConstraints), QpStatus::kSolved);
  EXPECT_FALSE(s.factorReused());
  DenseQpSolver cold(qp.nv(), qp.nc());
  ASSERT_EQ(cold.solve(changed), QpStatus::kSolved);
  expectSameSolution(s, cold, 1e-9);

  // A bound that becomes an equality changes the equality set: no reuse either.
  ASSERT_EQ(s.solve(qp, DenseQpReuse::kHessianAndConstraints), QpStatus::kSolved);
  DenseQp fixed = qp;
  fixed.lb[0] = fixed.ub[0] = 0.25;
  ASSERT_EQ(s.solve(fixed, DenseQpReuse::kHessianAndConstraints), QpStatus::kSolved);
  EXPECT_FALSE(s.factorReused());
  EXPECT_NEAR(s.x()[0], 0.25, 1e-12);
  ASSERT_EQ(cold.solve(fixed), QpStatus::kSolved);
  expectSameSolution(s, cold, 1e-9);

  // kHessian alone never carries the factor over; neither does a reset warm start.
  ASSERT_EQ(s.solve(qp, DenseQpReuse::kHessian), QpStatus::kSolved);
  EXPECT_FALSE(s.factorReused());
  s.resetWarmStart();
  ASSERT_EQ(s.solve(qp, DenseQpReuse::kHessianAndConstraints), QpStatus::kSolved);
  EXPECT_FALSE(s.factorReused());
}

TEST(DenseQpReuse, ReuseChainsAreBounded) {
  std::mt19937 rng(9);
  DenseQp qp = slackQp(15, 8, rng);
  DenseQpSolver s(qp.nv(), qp.nc());
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  for (int i = 0; i < DenseQpSolver::kMaxFactorReuses; ++i) {
    ASSERT_EQ(s.solve(qp, DenseQpReuse::kHessianAndConstraints), QpStatus::kSolved);
    ASSERT_TRUE(s.factorReused()) << "solve " << i;
  }
  ASSERT_EQ(s.solve(qp, DenseQpReuse::kHessianAndConstraints), QpStatus::kSolved);
  EXPECT_FALSE(s.factorReused());  // rebuilt from L⁻ᵀ, then the chain starts again
  ASSERT_EQ(s.solve(qp, DenseQpReuse::kHessianAndConstraints), QpStatus::kSolved);
  EXPECT_TRUE(s.factorReused());
}

TEST(DenseQpReuse, UncoupledDiagonalTailMatchesThePermutedProblem) {
  // With the slacks first, no row of H is diagonal-only below a coupled one, so the whole of H
  // goes through the general factorisation; the solutions must agree.
  std::mt19937 rng(11);
  const int nu = 25, ns = 12, nv = nu + ns;
  const DenseQp qp = slackQp(nu, ns, rng);
  Eigen::VectorXi perm(nv);  // new index of old variable i
  for (int i = 0; i < nu; ++i) perm[i] = ns + i;
  for (int i = 0; i < ns; ++i) perm[nu + i] = i;
  DenseQp pq(nv, qp.nc());
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nv; ++i) pq.H(perm[i], perm[j]) = qp.H(i, j);
    pq.g[perm[j]] = qp.g[j];
    pq.lb[perm[j]] = qp.lb[j];
    pq.ub[perm[j]] = qp.ub[j];
    pq.A.col(perm[j]) = qp.A.col(j);
  }
  pq.lbA = qp.lbA;
  pq.ubA = qp.ubA;
  DenseQpSolver a(nv, qp.nc()), b(nv, qp.nc());
  ASSERT_EQ(a.solve(qp), QpStatus::kSolved) << a.message();
  ASSERT_EQ(b.solve(pq), QpStatus::kSolved) << b.message();
  EXPECT_EQ(a.regularization(), 0.0);
  for (int i = 0; i < nv; ++i) {
    EXPECT_NEAR(a.x()[i], b.x()[perm[i]], 1e-9) << i;
    EXPECT_NEAR(a.yBounds()[i], b.yBounds()[perm[i]], 1e-8) << i;
  }
  EXPECT_LT(maxDiff(a.yConstraints(), b.yConstraints()), 1e-8);

  // An indefinite tail entry is still rejected.
  DenseQp bad = qp;
  bad.H(nv - 1, nv - 1) = -1.0;
  EXPECT_EQ(a.solve(bad), QpStatus::kInvalidInput);
  EXPECT_NE(std::string(a.message()).find("semidefinite"), std::string::npos) << a.message();
}

TEST(DenseQpReuse, ReusedSolvesNeverAllocate) {
  if (!so3nmpc::testing::AllocationGuard::active()) {
    GTEST_SKIP() << "malloc counting is off under sanitizers";
  }
  std::mt19937 rng(13);
  DenseQp qp = slackQp(60, 31, rng);
  DenseQp moved = qp;
  perturb(&moved, 0.3, rng);
  DenseQpSolver s(qp.nv(), qp.nc());
  int reused = 0;
  {
    const so3nmpc::testing::AllocationGuard guard;
    s.solve(qp);
    for (int i = 0; i < 4; ++i) {
      s.solve(i % 2 == 0 ? moved : qp, DenseQpReuse::kHessianAndConstraints);
      reused += s.factorReused() ? 1 : 0;
    }
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_EQ(reused, 4);
}

}  // namespace
