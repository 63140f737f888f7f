// Random QPs: against a brute-force active-set enumeration, against the KKT conditions, warm
// start against cold start, and the no-allocation guarantee.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <tuple>
#include <utility>
#include <vector>

#include "so3nmpc/qp/dense_qp_solver.hpp"
#include "testing/alloc_counter.hpp"

namespace {

using so3nmpc::qp::DenseQp;
using so3nmpc::qp::DenseQpSolver;
using so3nmpc::qp::QpStatus;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct RandomQpOptions {
  int rank = -1;              ///< rank of H; −1: full rank plus a ridge (strictly convex)
  bool feasible = true;       ///< bounds built around a known point
  double equality_rows = 0.05;
  double one_sided = 0.3;     ///< probability that a row or bound has only one side
  bool duplicates = false;    ///< row 1 repeats row 0, row 2 is twice row 0 (degenerate)
};

DenseQp randomQp(int nv, int nc, std::mt19937& rng, const RandomQpOptions& o = {}) {
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto randn = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int j = 0; j < c; ++j) {
      for (int i = 0; i < r; ++i) M(i, j) = normal(rng);
    }
    return M;
  };
  DenseQp qp(nv, nc);
  if (o.rank < 0) {
    const Eigen::MatrixXd M = randn(nv, nv);
    qp.H = M.transpose() * M / nv + 0.1 * Eigen::MatrixXd::Identity(nv, nv);
  } else {
    const Eigen::MatrixXd M = randn(o.rank, nv);
    qp.H = M.transpose() * M / nv;
  }
  qp.H = 0.5 * (qp.H + qp.H.transpose()).eval();
  qp.g = 3.0 * randn(nv, 1);
  qp.A = randn(nc, nv);
  const Eigen::VectorXd x0 = randn(nv, 1);
  const Eigen::VectorXd v0 = qp.A * x0;
  auto sides = [&](double centre, double& lo, double& hi, bool allow_equality) {
    if (!o.feasible) centre += 3.0 * normal(rng);
    if (allow_equality && unit(rng) < o.equality_rows) {
      lo = hi = centre;
      return;
    }
    lo = centre - 0.1 - unit(rng);
    hi = centre + 0.1 + unit(rng);
    const double side = unit(rng);
    if (side < 0.5 * o.one_sided) lo = -kInf;
    else if (side < o.one_sided) hi = kInf;
  };
  for (int j = 0; j < nv; ++j) sides(x0[j], qp.lb[j], qp.ub[j], false);
  for (int i = 0; i < nc; ++i) sides(v0[i], qp.lbA[i], qp.ubA[i], true);
  if (o.duplicates && nc >= 2) {
    qp.A.row(1) = qp.A.row(0);
    qp.lbA[1] = qp.lbA[0];
    qp.ubA[1] = qp.ubA[0];
    if (nc >= 3) {
      qp.A.row(2) = 2.0 * qp.A.row(0);
      qp.lbA[2] = 2.0 * qp.lbA[0];
      qp.ubA[2] = 2.0 * qp.ubA[0];
    }
  }
  return qp;
}

struct BruteForce {
  bool feasible = false;
  double objective = kInf;
  Eigen::VectorXd x;
};

/// The optimum of a QP is the best primal-feasible solution of the equality QP over all sets of
/// active constraint sides whose KKT matrix is nonsingular: an optimum always has such an active
/// set (dependent constraints can be left out, by Carathéodory; for a singular H, moving along
/// a null direction of the reduced Hessian keeps the objective until a new constraint is hit,
/// which for a bounded feasible set always happens).
BruteForce bruteForce(const DenseQp& qp) {
  struct Side {
    Eigen::RowVectorXd a;
    double b;
  };
  const int nv = qp.nv();
  std::vector<std::vector<Side>> options;  // per constraint: its possible sides
  for (int k = 0; k < nv + qp.nc(); ++k) {
    const bool bound = k < nv;
    Eigen::RowVectorXd a = bound ? Eigen::RowVectorXd::Unit(nv, k) : Eigen::RowVectorXd(qp.A.row(k - nv));
    const double lo = bound ? qp.lb[k] : qp.lbA[k - nv];
    const double hi = bound ? qp.ub[k] : qp.ubA[k - nv];
    std::vector<Side> s;
    if (lo > -kInf) s.push_back({a, lo});
    if (hi < kInf && hi != lo) s.push_back({a, hi});
    options.push_back(s);
  }
  BruteForce best;
  const int m = static_cast<int>(options.size());
  std::vector<int> choice(m, 0);  // 0 inactive, 1.. side index + 1
  std::vector<const Side*> active;
  while (true) {
    active.clear();
    for (int k = 0; k < m; ++k) {
      if (choice[k] > 0) active.push_back(&options[k][choice[k] - 1]);
    }
    const int q = static_cast<int>(active.size());
    if (q <= nv) {
      Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nv + q, nv + q);
      Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nv + q);
      K.topLeftCorner(nv, nv) = qp.H;
      rhs.head(nv) = -qp.g;
      for (int j = 0; j < q; ++j) {
        K.block(nv + j, 0, 1, nv) = active[j]->a;
        K.block(0, nv + j, nv, 1) = active[j]->a.transpose();
        rhs[nv + j] = active[j]->b;
      }
      Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
      if (lu.rank() == nv + q) {
        const Eigen::VectorXd x = lu.solve(rhs).head(nv);
        const Eigen::VectorXd Ax = qp.A * x;
        // Round-off in x grows with |x|: the feasibility test scales with it.
        const double tol = 1e-9 * (1.0 + x.lpNorm<Eigen::Infinity>());
        bool feasible = true;
        for (int j = 0; j < nv; ++j) feasible = feasible && x[j] >= qp.lb[j] - tol && x[j] <= qp.ub[j] + tol;
        for (int i = 0; i < qp.nc(); ++i) {
          const double row_tol = tol * (1.0 + qp.A.row(i).lpNorm<1>());
          feasible = feasible && Ax[i] >= qp.lbA[i] - row_tol && Ax[i] <= qp.ubA[i] + row_tol;
        }
        if (feasible) {
          const double f = 0.5 * x.dot(qp.H * x) + qp.g.dot(x);
          if (f < best.objective) {
            best.objective = f;
            best.x = x;
            best.feasible = true;
          }
        }
      }
    }
    int k = 0;
    while (k < m && choice[k] == static_cast<int>(options[k].size())) choice[k++] = 0;
    if (k == m) break;
    ++choice[k];
  }
  return best;
}

/// KKT conditions of (x, yBounds, yConstraints) for qp, checked from scratch. Returns the
/// largest of: the primal violation, and the stationarity, multiplier-sign and complementarity
/// errors relative to the size of the data and multipliers, 1 + ‖g‖∞ + ‖y‖∞.
double kktViolation(const DenseQp& qp, const DenseQpSolver& s) {
  const Eigen::VectorXd grad = qp.H * s.x() + qp.g + s.yBounds() + qp.A.transpose() * s.yConstraints();
  double dual = grad.lpNorm<Eigen::Infinity>();
  double primal = 0.0;
  auto side = [&](double v, double lo, double hi, double y) {
    primal = std::max({primal, lo - v, v - hi});
    if (y > 0.0) dual = std::max(dual, hi == kInf ? y : y * std::abs(hi - v));
    if (y < 0.0) dual = std::max(dual, lo == -kInf ? -y : -y * std::abs(v - lo));
  };
  for (int j = 0; j < qp.nv(); ++j) side(s.x()[j], qp.lb[j], qp.ub[j], s.yBounds()[j]);
  const Eigen::VectorXd Ax = qp.A * s.x();
  for (int i = 0; i < qp.nc(); ++i) side(Ax[i], qp.lbA[i], qp.ubA[i], s.yConstraints()[i]);
  const double scale = 1.0 + qp.g.lpNorm<Eigen::Infinity>() + s.yBounds().lpNorm<Eigen::Infinity>() +
                       s.yConstraints().lpNorm<Eigen::Infinity>();
  return std::max(primal, dual / scale);
}

TEST(DenseQpRandom, MatchesBruteForceEnumeration) {
  std::mt19937 rng(7);
  int solved = 0;
  int infeasible = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int nv = 2 + trial % 4;
    const int nc = 1 + trial % 4;
    RandomQpOptions o;
    o.feasible = trial % 3 != 0;
    o.equality_rows = 0.15;
    o.duplicates = trial % 5 == 0;
    const DenseQp qp = randomQp(nv, nc, rng, o);
    const BruteForce ref = bruteForce(qp);
    DenseQpSolver s(nv, nc);
    const QpStatus status = s.solve(qp);
    if (!ref.feasible) {
      EXPECT_EQ(status, QpStatus::kInfeasible) << "trial " << trial;
      ++infeasible;
      continue;
    }
    ASSERT_EQ(status, QpStatus::kSolved) << "trial " << trial << ": " << s.message();
    ++solved;
    // Some random instances have |x| ~ 1e4 and multipliers to match, hence relative tolerances.
    EXPECT_NEAR(s.objective(), ref.objective, 1e-7 * (1.0 + std::abs(ref.objective))) << "trial " << trial;
    EXPECT_LT((s.x() - ref.x).lpNorm<Eigen::Infinity>(), 1e-7 * (1.0 + ref.x.lpNorm<Eigen::Infinity>()))
        << "trial " << trial;
    EXPECT_LT(kktViolation(qp, s), 1e-9) << "trial " << trial;
  }
  // Both outcomes were exercised.
  EXPECT_GT(solved, 100);
  EXPECT_GT(infeasible, 20);
}

TEST(DenseQpRandom, SingularHessiansMatchBruteForceObjective) {
  std::mt19937 rng(23);
  int solved = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int nv = 2 + trial % 4;
    const int nc = 1 + trial % 3;
    RandomQpOptions o;
    o.rank = trial % nv;  // 0 (an LP) .. nv − 1
    o.one_sided = 0.0;    // boxed: the optimum exists
    o.equality_rows = 0.1;
    o.duplicates = trial % 4 == 0;
    const DenseQp qp = randomQp(nv, nc, rng, o);
    const BruteForce ref = bruteForce(qp);
    ASSERT_TRUE(ref.feasible);
    DenseQpSolver s(nv, nc);
    ASSERT_EQ(s.solve(qp), QpStatus::kSolved) << "trial " << trial << ": " << s.message();
    ++solved;
    EXPECT_NEAR(s.objective(), ref.objective, 1e-8 * (1.0 + std::abs(ref.objective))) << "trial " << trial;
    EXPECT_LT(kktViolation(qp, s), 1e-8) << "trial " << trial;
  }
  EXPECT_EQ(solved, 200);
}

TEST(DenseQpRandom, MediumStrictlyConvexSatisfyKkt) {
  std::mt19937 rng(11);
  for (const auto& [nv, nc] : {std::pair{60, 100}, std::pair{120, 200}}) {
    for (int trial = 0; trial < 3; ++trial) {
      const DenseQp qp = randomQp(nv, nc, rng);
      DenseQpSolver s(nv, nc);
      ASSERT_EQ(s.solve(qp), QpStatus::kSolved) << nv << "/" << nc << ": " << s.message();
      EXPECT_EQ(s.regularization(), 0.0);
      EXPECT_GT(s.activeSetSize(), 5);
      EXPECT_LT(kktViolation(qp, s), 1e-8) << nv << "/" << nc << " trial " << trial;
    }
  }
}

TEST(DenseQpRandom, SingularHessiansSatisfyKkt) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 6; ++trial) {
    const int nv = 30;
    RandomQpOptions o;
    o.rank = trial * 5;  // 0 (an LP) .. 25
    o.one_sided = 0.0;   // every variable boxed: the optimum exists
    const DenseQp qp = randomQp(nv, 40, rng, o);
    DenseQpSolver s(nv, 40);
    ASSERT_EQ(s.solve(qp), QpStatus::kSolved) << "rank " << o.rank << ": " << s.message();
    EXPECT_GT(s.regularization(), 0.0);
    EXPECT_LT(kktViolation(qp, s), 1e-7) << "rank " << o.rank;
  }
}

TEST(DenseQpRandom, WarmStartTakesFewerIterationsAndAgreesWithColdStart) {
  std::mt19937 rng(17);
  std::normal_distribution<double> normal;
  for (const auto& [nv, nc, rank] : {std::tuple{60, 100, -1}, std::tuple{120, 200, -1},
                                     std::tuple{40, 60, 20}}) {
    RandomQpOptions o;
    o.rank = rank;
    o.one_sided = rank < 0 ? 0.3 : 0.0;
    DenseQp qp = randomQp(nv, nc, rng, o);
    DenseQpSolver warm(nv, nc);
    ASSERT_EQ(warm.solve(qp), QpStatus::kSolved) << warm.message();
    // A neighbouring problem, as between two control steps.
    for (int j = 0; j < nv; ++j) qp.g[j] += 3e-2 * normal(rng);
    for (int i = 0; i < nc; ++i) {
      const double shift = 3e-2 * normal(rng);
      qp.lbA[i] += shift;
      qp.ubA[i] += shift;
    }
    ASSERT_EQ(warm.solve(qp), QpStatus::kSolved) << warm.message();
    DenseQpSolver cold(nv, nc);
    ASSERT_EQ(cold.solve(qp), QpStatus::kSolved) << cold.message();
    EXPECT_LT(warm.iterations(), cold.iterations()) << nv << "/" << nc;
    EXPECT_LT(warm.iterations(), cold.iterations() / 4 + 1) << nv << "/" << nc;
    EXPECT_NEAR(warm.objective(), cold.objective(), 1e-9 * (1.0 + std::abs(cold.objective())));
    if (rank < 0) {
      EXPECT_LT((warm.x() - cold.x()).lpNorm<Eigen::Infinity>(), 1e-8);
    }
    EXPECT_LT(kktViolation(qp, warm), 1e-7);

    // resetWarmStart() really forgets: the same solver then repeats the cold iteration count.
    warm.resetWarmStart();
    ASSERT_EQ(warm.solve(qp), QpStatus::kSolved);
    EXPECT_EQ(warm.iterations(), cold.iterations());
  }
}

TEST(DenseQpRandom, SolveNeverAllocates) {
  std::mt19937 rng(19);
  DenseQp qp = randomQp(60, 100, rng);
  RandomQpOptions singular;
  singular.rank = 10;
  singular.one_sided = 0.0;
  const DenseQp lp_like = randomQp(60, 100, rng, singular);
  DenseQp infeasible = qp;
  infeasible.lb.setConstant(1.0);
  infeasible.ub.setConstant(2.0);
  infeasible.A.row(0).setConstant(-1.0);
  infeasible.lbA[0] = 0.0;
  infeasible.ubA[0] = kInf;
  DenseQp invalid = qp;
  invalid.g[3] = std::numeric_limits<double>::quiet_NaN();

  // A ray of zero curvature, unbounded and then stopped by a far bound.
  DenseQp ray(2, 0);
  ray.H(1, 1) = 1.0;
  ray.g << -1, 0;
  ray.lb << 0, -1;
  ray.ub << kInf, 1;
  DenseQp far_bound = ray;
  far_bound.ub[0] = 1e9;
  DenseQpSolver small(2, 0);

  DenseQpSolver s(60, 100);
  QpStatus st[10];
  double sink = 0.0;
  {
    so3nmpc::testing::AllocationGuard guard;
    st[0] = s.solve(qp);        // cold, first call
    qp.g *= 1.01;
    st[1] = s.solve(qp, true);  // warm, factor reused
    st[2] = s.solve(qp);        // warm, refactorised
    st[3] = s.solve(lp_like);   // proximal path
    st[4] = s.solve(lp_like);   // proximal, warm
    st[5] = s.solve(infeasible);
    st[6] = s.solve(invalid);
    s.resetWarmStart();
    st[7] = s.solve(qp);
    st[8] = small.solve(ray);
    st[9] = small.solve(far_bound);
    const auto k = s.kkt(qp);
    sink = k.stationarity + s.x()[0] + s.yBounds()[0] + s.yConstraints()[0] + s.objective();
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_TRUE(std::isfinite(sink));
  EXPECT_EQ(st[0], QpStatus::kSolved);
  EXPECT_EQ(st[1], QpStatus::kSolved);
  EXPECT_EQ(st[2], QpStatus::kSolved);
  EXPECT_EQ(st[3], QpStatus::kSolved);
  EXPECT_EQ(st[4], QpStatus::kSolved);
  EXPECT_EQ(st[5], QpStatus::kInfeasible);
  EXPECT_EQ(st[6], QpStatus::kInvalidInput);
  EXPECT_EQ(st[7], QpStatus::kSolved);
  EXPECT_EQ(st[8], QpStatus::kIterationLimit);
  EXPECT_EQ(st[9], QpStatus::kSolved);
}

}  // namespace
