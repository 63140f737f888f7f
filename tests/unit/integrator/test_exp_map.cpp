// The Crouch-Grossman stage exponential: both formulas, their derivatives, and how far the
// truncated series leaves SO(3).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <array>
#include <cmath>

#include "so3nmpc/integrator/exp_map.hpp"
#include "so3nmpc/lie/so3.hpp"

using namespace so3nmpc;

namespace {

// Rotation vectors covering theta = 0, the small-angle branch, generic angles and near pi.
const std::array<Vec3, 7> kPhis = {Vec3(0.0, 0.0, 0.0),         Vec3(2e-5, -1e-5, 3e-5),
                                   Vec3(0.01, -0.02, 0.015),   Vec3(0.3, -0.2, 0.5),
                                   Vec3(-1.1, 0.4, 0.9),       Vec3(0.0, 0.0, 3.1),
                                   Vec3(1.7, -1.9, 1.2)};

void checkDerivative(ExpMethod m, const Vec3& phi) {
  Mat3 E;
  std::array<Mat3, 3> dE;
  expMap(phi, m, &E, &dE);
  const double eps = 1e-6;
  for (int k = 0; k < 3; ++k) {
    Mat3 Ep, Em;
    expMap(phi + eps * Vec3::Unit(k), m, &Ep);
    expMap(phi - eps * Vec3::Unit(k), m, &Em);
    const Mat3 fd = (Ep - Em) / (2.0 * eps);
    EXPECT_LT((fd - dE[static_cast<std::size_t>(k)]).cwiseAbs().maxCoeff(), 1e-8)
        << toString(m) << " phi=" << phi.transpose() << " k=" << k;
  }
}

}  // namespace

TEST(ExpMap, RodriguesIsSo3Exp) {
  for (const Vec3& phi : kPhis) {
    Mat3 E;
    expMap(phi, ExpMethod::kRodrigues, &E);
    EXPECT_LT((E - so3::exp(phi)).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT(so3::orthonormalityError(E), 1e-15);
  }
}

TEST(ExpMap, DerivativesMatchFiniteDifferences) {
  for (const Vec3& phi : kPhis) {
    checkDerivative(ExpMethod::kRodrigues, phi);
    checkDerivative(ExpMethod::kTruncatedSeries, phi);
  }
}

TEST(ExpMap, TruncatedSeriesIsCubicTaylor) {
  // |E - exp| = |K^4/24 + ...|: shrinks by 2^4 when phi halves (a quadratic series gives 2^3).
  const Vec3 dir = Vec3(0.3, -0.5, 0.8).normalized();
  double prev = 0.0;
  for (double t : {0.2, 0.1, 0.05}) {
    Mat3 E;
    expMap(t * dir, ExpMethod::kTruncatedSeries, &E);
    const double err = (E - so3::exp(t * dir)).norm();
    EXPECT_NEAR(err / std::pow(t, 4), std::sqrt(2.0) / 24.0, 0.05 * std::sqrt(2.0) / 24.0);
    if (prev > 0.0) {
      EXPECT_NEAR(prev / err, 16.0, 1.0);
    }
    prev = err;
  }
}

TEST(ExpMap, TruncatedSeriesOrthonormalityDefect) {
  // E^T E - I = -K^4/12 - K^6/36 exactly: its spectral norm is theta^4/12 - theta^6/36.
  for (double t : {1e-3, 0.01, 0.05, 0.2, 0.5}) {
    const Vec3 phi = t * Vec3(0.6, -0.48, 0.64);
    Mat3 E;
    expMap(phi, ExpMethod::kTruncatedSeries, &E);
    const Mat3 D = E.transpose() * E - Mat3::Identity();
    const double spectral = Eigen::SelfAdjointEigenSolver<Mat3>(D).eigenvalues().cwiseAbs().maxCoeff();
    const double expected = std::pow(t, 4) / 12.0 - std::pow(t, 6) / 36.0;
    EXPECT_NEAR(spectral, expected, 1e-3 * expected + 1e-16) << "theta=" << t;
    EXPECT_LT(E.determinant(), 1.0);  // the defect shrinks volume: det = 1 - theta^4/24 + ...
  }
  // The figure quoted in docs/integrator.md: theta = 0.05 (10 rad/s over 5 ms) gives 5.2e-7.
  Mat3 E;
  expMap(Vec3(0.0, 0.05, 0.0), ExpMethod::kTruncatedSeries, &E);
  EXPECT_NEAR(so3::orthonormalityError(E), 5.2e-7, 0.01e-7);
}
