// Riccati solvers: residual, stability, the double integrator's closed form, the discrete ->
// continuous limit, agreement with plain value iteration, and clear errors on bad problems.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

#include "so3nmpc/control/lqr.hpp"

namespace so3nmpc {
namespace {

using Eigen::MatrixXd;

MatrixXd doubleIntegratorA() { return (MatrixXd(2, 2) << 0, 1, 0, 0).finished(); }
MatrixXd doubleIntegratorB() { return (MatrixXd(2, 1) << 0, 1).finished(); }

double maxRealEigenvalue(const MatrixXd& M) {
  Eigen::EigenSolver<MatrixXd> es(M, false);
  return es.eigenvalues().real().maxCoeff();
}
double spectralRadius(const MatrixXd& M) {
  Eigen::EigenSolver<MatrixXd> es(M, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

// A x 3 system with a non-normal, unstable, coupled A and two inputs: nothing symmetric to hide
// a transposed product.
MatrixXd coupledA() {
  return (MatrixXd(3, 3) << 0.3, 1.2, -0.4, -0.7, 0.1, 2.0, 0.5, -0.2, -0.9).finished();
}
MatrixXd coupledB() { return (MatrixXd(3, 2) << 1.0, 0.0, 0.3, -0.5, 0.0, 2.0).finished(); }
MatrixXd coupledQ() {
  return (MatrixXd(3, 3) << 2.0, 0.3, 0.0, 0.3, 1.0, -0.2, 0.0, -0.2, 0.5).finished();
}
MatrixXd coupledR() { return (MatrixXd(2, 2) << 1.0, 0.2, 0.2, 0.5).finished(); }

TEST(ContinuousLqr, DoubleIntegratorMatchesClosedForm) {
  // X = [x1 x2; x2 x3]: the (1,1) entry gives x2 = sqrt(q_p r), (2,2) gives
  // x3 = sqrt(r (q_v + 2 x2)), (1,2) gives x1 = x2 x3 / r; so K = B^T X / r =
  // [sqrt(q_p / r), sqrt((q_v + 2 sqrt(q_p r)) / r)].
  for (const auto& [qp, qv, r] : {std::tuple{1.0, 1.0, 1.0}, std::tuple{36.0, 4.0, 0.5},
                                  std::tuple{0.01, 50.0, 3.0}, std::tuple{400.0, 0.0, 1.0}}) {
    const MatrixXd Q = (MatrixXd(2, 2) << qp, 0, 0, qv).finished();
    const MatrixXd R = MatrixXd::Constant(1, 1, r);
    const LqrSolution s = solveContinuousLqr(doubleIntegratorA(), doubleIntegratorB(), Q, R);
    const double kp = std::sqrt(qp / r);
    const double kv = std::sqrt((qv + 2.0 * std::sqrt(qp * r)) / r);
    EXPECT_NEAR(s.K(0, 0), kp, 1e-9 * std::max(1.0, kp)) << qp << " " << qv << " " << r;
    EXPECT_NEAR(s.K(0, 1), kv, 1e-9 * std::max(1.0, kv)) << qp << " " << qv << " " << r;
    const double x2 = std::sqrt(qp * r), x3 = std::sqrt(r * (qv + 2.0 * x2));
    EXPECT_NEAR(s.X(0, 0), x2 * x3 / r, 1e-9 * std::max(1.0, x2 * x3 / r));
    EXPECT_NEAR(s.X(0, 1), x2, 1e-9 * std::max(1.0, x2));
    EXPECT_NEAR(s.X(1, 1), x3, 1e-9 * std::max(1.0, x3));
  }
}

TEST(ContinuousLqr, CoupledSystemResidualAndStability) {
  const LqrSolution s = solveContinuousLqr(coupledA(), coupledB(), coupledQ(), coupledR());
  EXPECT_LT(continuousRiccatiResidual(coupledA(), coupledB(), coupledQ(), coupledR(), s.X), 1e-10);
  EXPECT_LT((s.X - s.X.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<MatrixXd>(s.X).eigenvalues().minCoeff(), 0.0);
  EXPECT_LT(maxRealEigenvalue(coupledA() - coupledB() * s.K), 0.0);
  ASSERT_GT(maxRealEigenvalue(coupledA()), 0.0);  // the open loop really was unstable
  // K = R^-1 B^T X, not its transpose or B X.
  const MatrixXd K = coupledR().inverse() * coupledB().transpose() * s.X;
  EXPECT_LT((s.K - K).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(ContinuousLqr, TripleIntegratorWithIntegralStateIsStable) {
  const MatrixXd A = (MatrixXd(3, 3) << 0, 1, 0, 0, 0, 1, 0, 0, 0).finished();
  const MatrixXd B = (MatrixXd(3, 1) << 0, 0, 1).finished();
  const MatrixXd Q = Eigen::Vector3d(4.0, 36.0, 4.0).asDiagonal();
  const MatrixXd R = MatrixXd::Identity(1, 1);
  const LqrSolution s = solveContinuousLqr(A, B, Q, R);
  EXPECT_LT(continuousRiccatiResidual(A, B, Q, R, s.X), 1e-9);
  EXPECT_LT(maxRealEigenvalue(A - B * s.K), 0.0);
  // Integral weight only: q_int alone must still give a stabilising gain on all three states.
  EXPECT_GT(s.K(0, 0), 0.0);
  EXPECT_GT(s.K(0, 1), 0.0);
  EXPECT_GT(s.K(0, 2), 0.0);
}

TEST(DiscreteLqr, AgreesWithValueIteration) {
  const double h = 0.1;
  const MatrixXd Ad = MatrixXd::Identity(3, 3) + h * coupledA();
  const MatrixXd Bd = h * coupledB();
  const MatrixXd Q = coupledQ(), R = coupledR();
  const LqrSolution s = solveDiscreteLqr(Ad, Bd, Q, R);
  EXPECT_LT(discreteRiccatiResidual(Ad, Bd, Q, R, s.X), 1e-10);
  EXPECT_LT(spectralRadius(Ad - Bd * s.K), 1.0);
  // Independent reference: iterate the Riccati difference equation to its fixed point.
  MatrixXd P = Q;
  for (int k = 0; k < 20000; ++k) {
    const MatrixXd S = R + Bd.transpose() * P * Bd;
    const MatrixXd Kp = S.inverse() * Bd.transpose() * P * Ad;
    P = Ad.transpose() * P * (Ad - Bd * Kp) + Q;
  }
  EXPECT_LT((s.X - P).cwiseAbs().maxCoeff(), 1e-8 * P.cwiseAbs().maxCoeff());
  const MatrixXd K = (R + Bd.transpose() * P * Bd).inverse() * Bd.transpose() * P * Ad;
  EXPECT_LT((s.K - K).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(DiscreteLqr, EulerDiscretisationConvergesToContinuous) {
  // DARE of (I + hA, hB, hQ, hR) approaches the CARE solution as h -> 0, error O(h).
  const LqrSolution c = solveContinuousLqr(coupledA(), coupledB(), coupledQ(), coupledR());
  double prev = 1e300;
  for (double h : {1e-2, 1e-3, 1e-4}) {
    const LqrSolution d =
        solveDiscreteLqr(MatrixXd::Identity(3, 3) + h * coupledA(), h * coupledB(),
                         h * coupledQ(), h * coupledR());
    const double err = (d.X - c.X).cwiseAbs().maxCoeff();
    EXPECT_LT(err, prev / 5.0) << "h = " << h;
    prev = err;
  }
  EXPECT_LT(prev, 1e-2);
}

enum class Which { kBoth, kContinuous, kDiscrete };

void expectInvalid(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                   const std::string& fragment, Which which = Which::kBoth) {
  for (bool discrete : {false, true}) {
    if ((which == Which::kContinuous && discrete) || (which == Which::kDiscrete && !discrete))
      continue;
    try {
      if (discrete)
        solveDiscreteLqr(A, B, Q, R);
      else
        solveContinuousLqr(A, B, Q, R);
      ADD_FAILURE() << "expected std::invalid_argument containing '" << fragment << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  }
}

TEST(Lqr, RejectsNonStabilisable) {
  // The first state is unstable (continuous: +1; discrete: 2) and B cannot reach it.
  const MatrixXd A = (MatrixXd(2, 2) << 1.0, 0.0, 0.0, -0.5).finished();
  const MatrixXd B = (MatrixXd(2, 1) << 0.0, 1.0).finished();
  expectInvalid(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1), "not stabilisable",
                Which::kContinuous);
  const MatrixXd Ad = (MatrixXd(2, 2) << 2.0, 0.0, 0.0, 0.5).finished();
  expectInvalid(Ad, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1), "not stabilisable",
                Which::kDiscrete);
}

TEST(Lqr, RejectsNonPositiveDefiniteR) {
  expectInvalid(doubleIntegratorA(), doubleIntegratorB(), MatrixXd::Identity(2, 2),
                MatrixXd::Constant(1, 1, 0.0), "R must be positive definite");
  expectInvalid(doubleIntegratorA(), doubleIntegratorB(), MatrixXd::Identity(2, 2),
                MatrixXd::Constant(1, 1, -1.0), "R must be positive definite");
  const MatrixXd R = (MatrixXd(2, 2) << 1.0, 0.0, 1.0, 1.0).finished();
  expectInvalid(coupledA(), coupledB(), coupledQ(), R, "R must be symmetric");
}

TEST(Lqr, RejectsIndefiniteQAndUndetectableModes) {
  const MatrixXd Qbad = (MatrixXd(2, 2) << 1.0, 0.0, 0.0, -1.0).finished();
  expectInvalid(doubleIntegratorA(), doubleIntegratorB(), Qbad, MatrixXd::Identity(1, 1),
                "Q must be positive semi-definite");
  // Only velocity is penalised: the position of a double integrator costs nothing and never
  // needs to return, so there is no stabilising optimum.
  const MatrixXd Qv = (MatrixXd(2, 2) << 0.0, 0.0, 0.0, 1.0).finished();
  expectInvalid(doubleIntegratorA(), doubleIntegratorB(), Qv, MatrixXd::Identity(1, 1),
                "not detectable", Which::kContinuous);
  const MatrixXd Ad = MatrixXd::Identity(2, 2) + 0.01 * doubleIntegratorA();
  expectInvalid(Ad, 0.01 * doubleIntegratorB(), Qv, MatrixXd::Identity(1, 1), "not detectable",
                Which::kDiscrete);
}

TEST(Lqr, RejectsBadDimensionsAndNonFinite) {
  expectInvalid(doubleIntegratorA(), MatrixXd::Zero(3, 1), MatrixXd::Identity(2, 2),
                MatrixXd::Identity(1, 1), "B must have 2 rows");
  expectInvalid(doubleIntegratorA(), doubleIntegratorB(), MatrixXd::Identity(3, 3),
                MatrixXd::Identity(1, 1), "Q must be 2x2");
  MatrixXd A = doubleIntegratorA();
  A(0, 0) = std::nan("");
  expectInvalid(A, doubleIntegratorB(), MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1),
                "finite");
}

}  // namespace
}  // namespace so3nmpc
