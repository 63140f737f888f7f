// One battery for every StateSpace: integrate/diff are inverse to each other, and every Jacobian
// matches central differences taken along the manifold (x <- integrate(x, h e_j)), so a wrong
// sign, a transposed block or a left-instead-of-right perturbation fails.
#include <gtest/gtest.h>

#include <random>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "so3nmpc/ocp/state_space.hpp"
#include "testing/alloc_counter.hpp"
#include "testing/finite_diff.hpp"
#include "testing/random_so3.hpp"

using namespace so3nmpc;
using namespace so3nmpc::ocp;
using so3nmpc::testing::randomRotation;
using so3nmpc::testing::randomRotationVector;
using so3nmpc::testing::randomVec3;

namespace {

constexpr double kH = 1e-6;

Vec12 randomState(std::mt19937& rng) {
  return packAttitude(randomRotation(rng), randomVec3(rng, 5.0));
}

TangentVec randomTangent(std::mt19937& rng, int ndx, double scale) {
  TangentVec d(ndx);
  for (int i = 0; i < ndx; ++i) d(i) = so3nmpc::testing::uniform(rng, -scale, scale);
  return d;
}

/// d integrate(x, dx)/d dx by central differences.
IntegrateJacobian numericJintegrate(const StateSpace& S, const Vec12& x, const TangentVec& dx) {
  IntegrateJacobian J(kNx, S.ndx());
  for (int j = 0; j < S.ndx(); ++j) {
    TangentVec p = dx, m = dx;
    p(j) += kH;
    m(j) -= kH;
    Vec12 xp, xm;
    S.integrate(x, p, &xp);
    S.integrate(x, m, &xm);
    J.col(j) = (xp - xm) / (2 * kH);
  }
  return J;
}

/// d diff(x0, x1 (+) e)/d e, or d diff(x0 (+) e, x1)/d e when `first` (ndx x ndx).
Eigen::MatrixXd numericDiffAlongManifold(const StateSpace& S, const Vec12& x0, const Vec12& x1,
                                         bool first) {
  Eigen::MatrixXd J(S.ndx(), S.ndx());
  for (int j = 0; j < S.ndx(); ++j) {
    TangentVec e = TangentVec::Zero(S.ndx());
    e(j) = kH;
    Vec12 p, m;
    S.integrate(first ? x0 : x1, e, &p);
    S.integrate(first ? x0 : x1, -e, &m);
    TangentVec dp, dm;
    S.diff(first ? p : x0, first ? x1 : p, &dp);
    S.diff(first ? m : x0, first ? x1 : m, &dm);
    J.col(j) = (dp - dm) / (2 * kH);
  }
  return J;
}

class StateSpaceBattery : public ::testing::TestWithParam<StateSpaceKind> {
 protected:
  std::unique_ptr<StateSpace> S = makeStateSpace(GetParam());
};

TEST_P(StateSpaceBattery, SizesAndKind) {
  EXPECT_EQ(S->kind(), GetParam());
  EXPECT_EQ(S->nx(), 12);
  EXPECT_EQ(S->ndx(), GetParam() == StateSpaceKind::kEuclidean ? 12 : 6);
}

TEST_P(StateSpaceBattery, IntegrateUndoesDiff) {
  std::mt19937 rng(11);
  for (int t = 0; t < 50; ++t) {
    const Vec12 x0 = randomState(rng);
    // Keep the relative rotation inside the logarithm's domain (angle < pi).
    const Vec12 x1 = packAttitude(attitudeOf(x0) * so3::exp(randomRotationVector(rng, 0.0, 3.0)),
                                  randomVec3(rng, 5.0));
    TangentVec d;
    S->diff(x0, x1, &d);
    ASSERT_EQ(d.size(), S->ndx());
    Vec12 back;
    S->integrate(x0, d, &back);
    EXPECT_LT((back - x1).cwiseAbs().maxCoeff(), 1e-12);
    TangentVec zero;
    S->diff(x1, x1, &zero);
    EXPECT_LT(zero.cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST_P(StateSpaceBattery, IntegrateAliasesOutput) {
  std::mt19937 rng(5);
  const Vec12 x = randomState(rng);
  const TangentVec d = randomTangent(rng, S->ndx(), 0.3);
  Vec12 expected;
  S->integrate(x, d, &expected);
  Vec12 y = x;
  S->integrate(y, d, &y);
  EXPECT_LT((y - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST_P(StateSpaceBattery, JacobianIntegrateMatchesFiniteDifferences) {
  std::mt19937 rng(12);
  for (int t = 0; t < 30; ++t) {
    const Vec12 x = randomState(rng);
    for (double scale : {0.0, 0.5, 2.5}) {
      const TangentVec dx = randomTangent(rng, S->ndx(), scale);
      IntegrateJacobian J;
      S->jacobianIntegrate(x, dx, &J);
      ASSERT_EQ(J.rows(), 12);
      ASSERT_EQ(J.cols(), S->ndx());
      EXPECT_LT(so3nmpc::testing::scaledMaxError(J, numericJintegrate(*S, x, dx)), 1e-8)
          << "scale " << scale;
    }
  }
}

TEST_P(StateSpaceBattery, JacobianDiffMatchesFiniteDifferencesAlongTheManifold) {
  std::mt19937 rng(13);
  for (int t = 0; t < 30; ++t) {
    const Vec12 x0 = randomState(rng);
    const double max_angle = t < 15 ? 0.3 : 2.8;  // near and far from x0
    const Vec12 x1 = packAttitude(
        attitudeOf(x0) * so3::exp(randomRotationVector(rng, 0.0, max_angle)), randomVec3(rng, 5.0));
    DiffJacobian J0, J1;
    S->jacobianDiff(x0, x1, &J0, &J1);
    ASSERT_EQ(J0.rows(), S->ndx());
    IntegrateJacobian T0, T1;
    const TangentVec zero = TangentVec::Zero(S->ndx());
    S->jacobianIntegrate(x0, zero, &T0);
    S->jacobianIntegrate(x1, zero, &T1);
    // Chain rule along the manifold: d diff / d e = J * d integrate / d e.
    const Eigen::MatrixXd A1 = J1 * T1, A0 = J0 * T0;
    EXPECT_LT(so3nmpc::testing::scaledMaxError(A1, numericDiffAlongManifold(*S, x0, x1, false)),
              1e-7);
    EXPECT_LT(so3nmpc::testing::scaledMaxError(A0, numericDiffAlongManifold(*S, x0, x1, true)),
              1e-7);
  }
}

TEST_P(StateSpaceBattery, DiffJacobianAtCoincidentPointsInvertsTheBasis) {
  // At x0 == x1 the change of the difference per change of x1 along the basis is the identity.
  std::mt19937 rng(14);
  const Vec12 x = randomState(rng);
  DiffJacobian J0, J1;
  S->jacobianDiff(x, x, &J0, &J1);
  IntegrateJacobian T;
  S->jacobianIntegrate(x, TangentVec::Zero(S->ndx()), &T);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(S->ndx(), S->ndx());
  EXPECT_LT((J1 * T - I).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((J0 * T + I).cwiseAbs().maxCoeff(), 1e-12);
}

TEST_P(StateSpaceBattery, AllocationFree) {
  std::mt19937 rng(15);
  const Vec12 x0 = randomState(rng), x1 = randomState(rng);
  const TangentVec d = randomTangent(rng, S->ndx(), 0.2);
  Vec12 y;
  TangentVec dd;
  IntegrateJacobian T;
  DiffJacobian J0, J1;
  so3nmpc::testing::AllocationGuard guard;
  S->integrate(x0, d, &y);
  S->diff(x0, x1, &dd);
  S->jacobianIntegrate(x0, d, &T);
  S->jacobianDiff(x0, x1, &J0, &J1);
  EXPECT_EQ(guard.count(), 0u);
}

INSTANTIATE_TEST_SUITE_P(AllSpaces, StateSpaceBattery,
                         ::testing::Values(StateSpaceKind::kEuclidean, StateSpaceKind::kTangent),
                         [](const ::testing::TestParamInfo<StateSpaceKind>& i) {
                           return std::string(toString(i.param));
                         });

TEST(EuclideanStateSpace, IsPlainAdditionInEveryDirection) {
  // The embedding's Jacobians hold off the manifold too (nothing restricts them to SO(3)).
  EuclideanStateSpace S;
  Vec12 x0, x1;
  x0.setRandom();
  x1.setRandom();
  TangentVec d;
  S.diff(x0, x1, &d);
  EXPECT_LT((d - (x1 - x0)).cwiseAbs().maxCoeff(), 1e-15);
  DiffJacobian J0, J1;
  S.jacobianDiff(x0, x1, &J0, &J1);
  EXPECT_TRUE(J1.isIdentity());
  EXPECT_TRUE((-J0).isIdentity());
  EXPECT_TRUE(S.isEuclidean());
}

TEST(TangentStateSpace, KeepsRotationsOnSO3AndUsesRightPerturbations) {
  TangentStateSpace S;
  std::mt19937 rng(17);
  const Mat3 R = randomRotation(rng);
  const Vec12 x = packAttitude(R, Vec3(1, 2, 3));
  TangentVec d(6);
  d << 0.4, -0.2, 0.1, 0.5, 0.0, -1.0;
  Vec12 y;
  S.integrate(x, d, &y);
  EXPECT_TRUE(so3::isRotation(attitudeOf(y), 1e-13));
  // Right perturbation: R exp(delta^), not exp(delta^) R.
  EXPECT_LT((attitudeOf(y) - R * so3::exp(d.head<3>())).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_GT((attitudeOf(y) - so3::exp(d.head<3>()) * R).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_LT((rateOf(y) - Vec3(1.5, 2.0, 2.0)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_FALSE(S.isEuclidean());
}

TEST(BodyTangentOfChange, RecoversTheBodyRotationVector) {
  std::mt19937 rng(18);
  for (int t = 0; t < 20; ++t) {
    const Mat3 R = randomRotation(rng);
    const Vec3 eps = randomVec3(rng, 1.0);
    const Mat3 dR = R * so3::hat(eps);
    const Vec3 got =
        bodyTangentOfChange(R) * Eigen::Map<const Eigen::Matrix<double, 9, 1>>(dR.data());
    EXPECT_LT((got - eps).cwiseAbs().maxCoeff(), 1e-14);
  }
}

}  // namespace
