// Small QPs whose solutions and multipliers are known by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "so3nmpc/qp/dense_qp_solver.hpp"

namespace {

using so3nmpc::qp::DenseQp;
using so3nmpc::qp::DenseQpSettings;
using so3nmpc::qp::DenseQpSolver;
using so3nmpc::qp::QpStatus;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTol = 1e-10;

/// Independent KKT check in the documented sign convention.
void expectKkt(const DenseQp& qp, const DenseQpSolver& s, double tol) {
  const Eigen::VectorXd grad = qp.H * s.x() + qp.g + s.yBounds() + qp.A.transpose() * s.yConstraints();
  EXPECT_LE(grad.lpNorm<Eigen::Infinity>(), tol) << "stationarity";
  auto side = [tol](double v, double lo, double hi, double y) {
    EXPECT_GE(v, lo - tol);
    EXPECT_LE(v, hi + tol);
    if (y > tol) {
      EXPECT_NEAR(v, hi, tol) << "positive multiplier away from the upper side";
    }
    if (y < -tol) {
      EXPECT_NEAR(v, lo, tol) << "negative multiplier away from the lower side";
    }
  };
  for (int j = 0; j < qp.nv(); ++j) side(s.x()[j], qp.lb[j], qp.ub[j], s.yBounds()[j]);
  const Eigen::VectorXd Ax = qp.A * s.x();
  for (int i = 0; i < qp.nc(); ++i) side(Ax[i], qp.lbA[i], qp.ubA[i], s.yConstraints()[i]);
  const auto k = s.kkt(qp);
  EXPECT_LE(k.stationarity, tol);
  EXPECT_LE(k.primal, tol);
  EXPECT_LE(k.complementarity, tol);
}

TEST(DenseQpSmall, EqualityConstraintsOnRowsAndBounds) {
  // min ½|x|² s.t. x0 + x1 + x2 = 3  →  x = (1, 1, 1), y = −1.
  DenseQp qp(3, 1);
  qp.H.setIdentity();
  qp.A << 1, 1, 1;
  qp.lbA << 3;
  qp.ubA << 3;
  DenseQpSolver s(3, 1);
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector3d(1, 1, 1)).norm(), kTol);
  EXPECT_NEAR(s.yConstraints()[0], -1.0, kTol);
  EXPECT_NEAR(s.objective(), 1.5, kTol);
  expectKkt(qp, s, kTol);

  // Fix x2 = 2 by lb == ub: x = (0.5, 0.5, 2), row multiplier −0.5, bound multiplier −1.5.
  qp.lb[2] = qp.ub[2] = 2.0;
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector3d(0.5, 0.5, 2.0)).norm(), kTol);
  EXPECT_NEAR(s.yConstraints()[0], -0.5, kTol);
  EXPECT_NEAR(s.yBounds()[2], -1.5, kTol);
  expectKkt(qp, s, kTol);
}

TEST(DenseQpSmall, ActiveAndInactiveBoundsWithSignedMultipliers) {
  // min ½|x − c|², c = (2, −3, 0.5, 7), box [−1, 1] on x0..x2, x3 free  →  x = clamp(c).
  DenseQp qp(4, 0);
  qp.H.setIdentity();
  const Eigen::Vector4d c(2.0, -3.0, 0.5, 7.0);
  qp.g = -c;
  qp.lb << -1, -1, -1, -kInf;
  qp.ub << 1, 1, 1, kInf;
  DenseQpSolver s(4, 0);
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector4d(1.0, -1.0, 0.5, 7.0)).norm(), kTol);
  // Upper side active → positive, lower side active → negative (y = c − x).
  EXPECT_NEAR(s.yBounds()[0], 1.0, kTol);
  EXPECT_NEAR(s.yBounds()[1], -2.0, kTol);
  EXPECT_EQ(s.yBounds()[2], 0.0);
  EXPECT_EQ(s.yBounds()[3], 0.0);
  EXPECT_EQ(s.activeSetSize(), 2);
  EXPECT_EQ(s.iterations(), 2);
  expectKkt(qp, s, kTol);
}

TEST(DenseQpSmall, DegenerateVertexWithMoreActiveConstraintsThanVariables) {
  // min ½|x − (2, 2)|² s.t. x ≤ 1 (bounds), x0 + x1 ≤ 2, x0 − x1 ≤ 0, 2x0 + x1 ≤ 3:
  // five constraints meet at the optimum (1, 1) in two dimensions.
  DenseQp qp(2, 3);
  qp.H.setIdentity();
  qp.g << -2, -2;
  qp.ub << 1, 1;
  qp.A << 1, 1, 1, -1, 2, 1;
  qp.ubA << 2, 0, 3;
  DenseQpSolver s(2, 3);
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(1, 1)).norm(), kTol);
  EXPECT_NEAR(s.objective(), 1.0 - 4.0, kTol);
  EXPECT_LE(s.activeSetSize(), 2);
  EXPECT_LT(s.iterations(), 10);
  expectKkt(qp, s, kTol);

  // The same vertex as an LP (H = 0, proximal path): min −x0 − x1.
  qp.H.setZero();
  qp.g << -1, -1;
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(1, 1)).norm(), 1e-9);
  EXPECT_NEAR(s.objective(), -2.0, 1e-9);
  expectKkt(qp, s, 1e-9);
}

TEST(DenseQpSmall, LinearProgramVertex) {
  // min −x0 − x1 s.t. x0 + 2x1 ≤ 4, 3x0 + x1 ≤ 6, x ≥ 0  →  x = (1.6, 1.2), y = (0.4, 0.2).
  DenseQp qp(2, 2);
  qp.g << -1, -1;
  qp.A << 1, 2, 3, 1;
  qp.ubA << 4, 6;
  qp.lb << 0, 0;
  DenseQpSolver s(2, 2);
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_GT(s.regularization(), 0.0);
  EXPECT_LT((s.x() - Eigen::Vector2d(1.6, 1.2)).norm(), 1e-9);
  EXPECT_NEAR(s.yConstraints()[0], 0.4, 1e-9);
  EXPECT_NEAR(s.yConstraints()[1], 0.2, 1e-9);
  EXPECT_NEAR(s.objective(), -2.8, 1e-9);
  expectKkt(qp, s, 1e-9);
}

TEST(DenseQpSmall, BealeDegenerateLpTerminates) {
  // Beale's LP, on which the simplex method with Dantzig's rule cycles at the degenerate origin:
  // min −¾x0 + 20x1 − ½x2 + 6x3  s.t.  ¼x0 − 8x1 − x2 + 9x3 ≤ 0,  ½x0 − 12x1 − ½x2 + 3x3 ≤ 0,
  // 0 ≤ x, x2 ≤ 1. Optimum x = (1, 0, 1, 0), objective −5/4.
  DenseQp qp(4, 2);
  qp.g << -0.75, 20, -0.5, 6;
  qp.A << 0.25, -8, -1, 9, 0.5, -12, -0.5, 3;
  qp.ubA << 0, 0;
  qp.lb.setZero();
  qp.ub[2] = 1.0;
  DenseQpSolver s(4, 2);
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved) << s.message();
  EXPECT_LT((s.x() - Eigen::Vector4d(1, 0, 1, 0)).norm(), 1e-9);
  EXPECT_NEAR(s.objective(), -1.25, 1e-9);
  EXPECT_LT(s.iterations(), 30);
  expectKkt(qp, s, 1e-9);
}

TEST(DenseQpSmall, RankDeficientHessian) {
  // H = diag(1, 0), g = (−1, 1), x1 ≥ −2: x0 from the curvature, x1 pushed onto its bound.
  DenseQp qp(2, 0);
  qp.H(0, 0) = 1.0;
  qp.g << -1, 1;
  qp.lb << -kInf, -2;
  DenseQpSolver s(2, 0);
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_GT(s.regularization(), 0.0);
  EXPECT_LT((s.x() - Eigen::Vector2d(1, -2)).norm(), 1e-9);
  EXPECT_NEAR(s.objective(), -2.5, 1e-9);
  EXPECT_NEAR(s.yBounds()[1], -1.0, 1e-9);
  expectKkt(qp, s, 1e-9);

  // Rank one: ½(x0 + x1)² − 2(x0 + x1) with x0 ≤ 0.5; every x with x0 + x1 = 2 is optimal.
  qp.H << 1, 1, 1, 1;
  qp.g << -2, -2;
  qp.lb << -kInf, -kInf;
  qp.ub << 0.5, kInf;
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_NEAR(s.x().sum(), 2.0, 1e-9);
  EXPECT_LE(s.x()[0], 0.5 + 1e-12);
  EXPECT_NEAR(s.objective(), -2.0, 1e-12);
  expectKkt(qp, s, 1e-9);
}

TEST(DenseQpSmall, ZeroCurvatureRays) {
  // min −x0 + ½x1² with x1 ∈ [−1, 1], x0 ≥ 0 and no upper bound on x0: unbounded below. The
  // proximal loop must notice the repeated step instead of running out its budget.
  DenseQp qp(2, 1);
  qp.H(1, 1) = 1.0;
  qp.g << -1, 0;
  qp.lb << 0, -1;
  qp.ub << kInf, 1;
  qp.A << 1, 1;  // x0 + x1 ≥ −5: inactive along the ray
  qp.lbA << -5;
  DenseQpSolver s(2, 1);
  EXPECT_EQ(s.solve(qp), QpStatus::kIterationLimit);
  EXPECT_NE(std::strstr(s.message(), "unbounded"), nullptr) << s.message();
  EXPECT_LT(s.proxIterations(), 10);

  // A far bound ends the ray: the solver jumps to it instead of creeping 1/ρ per iteration.
  qp.ub[0] = 1e9;
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved) << s.message();
  EXPECT_NEAR(s.x()[0], 1e9, 1e-6);
  EXPECT_NEAR(s.x()[1], 0.0, 1e-9);
  EXPECT_NEAR(s.objective(), -1e9, 1e-6);
  EXPECT_LT(s.proxIterations(), 10);
  expectKkt(qp, s, 1e-9);

  // The same along a general row: x0 + x1 ≤ 1e8 stops it.
  qp.ub[0] = kInf;
  qp.lbA[0] = -kInf;
  qp.ubA[0] = 1e8;
  s.resetWarmStart();
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved) << s.message();
  EXPECT_NEAR(s.x()[0] + s.x()[1], 1e8, 1e-7);  // a few ulps at 1e8
  EXPECT_LT(s.proxIterations(), 10);
  expectKkt(qp, s, 1e-7);
}

TEST(DenseQpSmall, DuplicateAndDependentRows) {
  // Three copies of x0 + x1 ≤ 2 around the optimum (1, 1) of ½|x − (2, 2)|²: the multipliers
  // may be split between the copies but must sum to 1.
  DenseQp qp(2, 3);
  qp.H.setIdentity();
  qp.g << -2, -2;
  qp.A << 1, 1, 1, 1, 1, 1;
  qp.ubA << 2, 2, 2;
  DenseQpSolver s(2, 3);
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(1, 1)).norm(), kTol);
  EXPECT_NEAR(s.yConstraints().sum(), 1.0, kTol);
  expectKkt(qp, s, kTol);

  // Dependent equalities: x0 + x1 = 2, again, and 2x0 + 2x1 = 4.
  qp.A << 1, 1, 1, 1, 2, 2;
  qp.lbA << 2, 2, 4;
  qp.ubA << 2, 2, 4;
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(1, 1)).norm(), kTol);
  EXPECT_NEAR(s.yConstraints()[0] + s.yConstraints()[1] + 2 * s.yConstraints()[2], 1.0, kTol);
  expectKkt(qp, s, kTol);
}

TEST(DenseQpSmall, ContradictoryConstraintsAreInfeasible) {
  DenseQpSolver s(2, 2, DenseQpSettings{});
  DenseQp qp(2, 2);
  qp.H.setIdentity();
  qp.g << 1, -1;
  // x0 + x1 ≥ 3 inside the box [0, 1]².
  qp.A << 1, 1, 0, 0;
  qp.lbA << 3, -kInf;
  qp.lb << 0, 0;
  qp.ub << 1, 1;
  EXPECT_EQ(s.solve(qp), QpStatus::kInfeasible);
  EXPECT_LT(s.iterations(), 10);
  EXPECT_STRNE(s.message(), "");

  // x0 − x1 ≥ 1 and x1 − x0 ≥ 1: each row is fine alone, their sum says 0 ≥ 2.
  qp.A << 1, -1, -1, 1;
  qp.lbA << 1, 1;
  qp.lb << -kInf, -kInf;
  qp.ub << kInf, kInf;
  EXPECT_EQ(s.solve(qp), QpStatus::kInfeasible);
  EXPECT_LT(s.iterations(), 10);

  // Inconsistent copies of an equality: x0 + x1 = 2 and x0 + x1 = 3.
  qp.A << 1, 1, 1, 1;
  qp.lbA << 2, 3;
  qp.ubA << 2, 3;
  EXPECT_EQ(s.solve(qp), QpStatus::kInfeasible);

  // The same with a singular Hessian (proximal path).
  qp.H.setZero();
  EXPECT_EQ(s.solve(qp), QpStatus::kInfeasible);

  // A zero row whose bounds exclude zero.
  qp.A.setZero();
  qp.lbA << 1, -kInf;
  qp.ubA << kInf, kInf;
  EXPECT_EQ(s.solve(qp), QpStatus::kInfeasible);
}

TEST(DenseQpSmall, InvalidInputLeavesSolutionAndWarmStartUntouched) {
  DenseQp qp(2, 1);
  qp.H << 2, 0, 0, 1;
  qp.g << -4, -4;
  qp.A << 1, 1;
  qp.ubA << 3;
  qp.ub << kInf, 1.5;
  DenseQpSolver s(2, 1);
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  ASSERT_GT(s.iterations(), 0);
  const Eigen::VectorXd x = s.x();
  const Eigen::VectorXd yb = s.yBounds();
  const Eigen::VectorXd yc = s.yConstraints();
  const double f = s.objective();

  auto expectRejected = [&](DenseQp bad, const char* field) {
    EXPECT_EQ(s.solve(bad), QpStatus::kInvalidInput) << field;
    EXPECT_EQ(s.status(), QpStatus::kInvalidInput);
    EXPECT_NE(std::strstr(s.message(), field), nullptr) << s.message();
    EXPECT_EQ(s.x(), x);
    EXPECT_EQ(s.yBounds(), yb);
    EXPECT_EQ(s.yConstraints(), yc);
    EXPECT_EQ(s.objective(), f);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  DenseQp bad = qp;
  bad.g[1] = nan;
  expectRejected(bad, "g[1]");
  bad = qp;
  bad.H(0, 1) = bad.H(1, 0) = nan;
  expectRejected(bad, "H(");
  bad = qp;
  bad.A(0, 0) = kInf;
  expectRejected(bad, "A(0,0)");
  bad = qp;
  bad.lb[0] = 2.0;
  bad.ub[0] = 1.0;
  expectRejected(bad, "lb[0]");
  bad = qp;
  bad.lbA[0] = 4.0;
  expectRejected(bad, "lbA[0]");
  bad = qp;
  bad.lb[1] = kInf;
  expectRejected(bad, "lb[1]");
  bad = qp;
  bad.ubA[0] = nan;
  expectRejected(bad, "ubA[0]");
  bad = qp;
  bad.H(0, 1) = 0.5;
  expectRejected(bad, "symmetric");
  bad = qp;
  bad.H << 1, 2, 2, 1;  // eigenvalues 3 and −1
  expectRejected(bad, "semidefinite");
  bad = qp;
  bad.g.resize(3);
  bad.g.setZero();
  expectRejected(bad, "resized");
  DenseQp wrong_size(3, 1);
  EXPECT_EQ(s.solve(wrong_size), QpStatus::kInvalidInput);
  EXPECT_EQ(s.x(), x);

  // The warm start survived: the original problem is solved again with no active-set change.
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_EQ(s.iterations(), 0);
  EXPECT_LT((s.x() - x).norm(), 1e-14);
}

TEST(DenseQpSmall, HessianUnchangedReusesTheFactor) {
  DenseQp qp(2, 0);
  qp.H << 2, 0, 0, 4;
  qp.g << -2, -4;
  DenseQpSolver s(2, 0);
  ASSERT_EQ(s.solve(qp), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(1, 1)).norm(), kTol);
  // A new linear term with the promise that H is unchanged.
  qp.g << -4, -4;
  ASSERT_EQ(s.solve(qp, true), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(2, 1)).norm(), kTol);
  // Breaking the promise shows the factor really is reused: the old H still decides x ...
  qp.H << 4, 0, 0, 4;
  ASSERT_EQ(s.solve(qp, true), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(2, 1)).norm(), kTol);
  // ... until the solver is allowed to refactorise.
  ASSERT_EQ(s.solve(qp, false), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(1, 1)).norm(), kTol);

  // RTI split: prepareHessian() factorises, the feedback solve reuses it.
  qp.H << 1, 0, 0, 2;
  ASSERT_TRUE(s.prepareHessian(qp));
  EXPECT_LT((s.x() - Eigen::Vector2d(1, 1)).norm(), kTol);  // the solution is not touched
  ASSERT_EQ(s.solve(qp, true), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(4, 2)).norm(), kTol);
  DenseQp bad = qp;
  bad.H << 1, 2, 2, 1;
  EXPECT_FALSE(s.prepareHessian(bad));
  EXPECT_NE(std::strstr(s.message(), "semidefinite"), nullptr) << s.message();
  EXPECT_LT((s.x() - Eigen::Vector2d(4, 2)).norm(), kTol);
  // With no valid factor left, solve(qp, true) must refactorise rather than use a stale one.
  ASSERT_EQ(s.solve(qp, true), QpStatus::kSolved);
  EXPECT_LT((s.x() - Eigen::Vector2d(4, 2)).norm(), kTol);
}

TEST(DenseQpSmall, IterationLimitIsReported) {
  // Needs one active-set change per bound; allow only two.
  DenseQp qp(4, 0);
  qp.H.setIdentity();
  qp.g.setConstant(-5.0);
  qp.ub.setConstant(1.0);
  DenseQpSettings settings;
  settings.max_iterations = 2;
  DenseQpSolver s(4, 0, settings);
  EXPECT_EQ(s.solve(qp), QpStatus::kIterationLimit);
  EXPECT_EQ(s.iterations(), 2);
  // With the default budget the same problem takes four changes.
  DenseQpSolver full(4, 0);
  ASSERT_EQ(full.solve(qp), QpStatus::kSolved);
  EXPECT_EQ(full.iterations(), 4);
}

TEST(DenseQpSmall, RejectsBadConstructionArguments) {
  EXPECT_THROW(DenseQp(0, 1), std::invalid_argument);
  EXPECT_THROW(DenseQp(2, -1), std::invalid_argument);
  EXPECT_THROW(DenseQpSolver(0, 1), std::invalid_argument);
  DenseQpSettings bad;
  bad.primal_tolerance = -1.0;
  EXPECT_THROW(DenseQpSolver(2, 1, bad), std::invalid_argument);
  bad = DenseQpSettings{};
  bad.max_iterations = 0;
  EXPECT_THROW(DenseQpSolver(2, 1, bad), std::invalid_argument);
}

TEST(DenseQpSmall, StatusNames) {
  EXPECT_STREQ(toString(QpStatus::kSolved), "solved");
  EXPECT_STREQ(toString(QpStatus::kInfeasible), "infeasible");
  EXPECT_STREQ(toString(QpStatus::kIterationLimit), "iteration_limit");
  EXPECT_STREQ(toString(QpStatus::kInvalidInput), "invalid_input");
}

}  // namespace
