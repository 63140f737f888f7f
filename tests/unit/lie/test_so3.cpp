// The SO(3) toolkit: the Sophus/manif battery (hat/vee, exp/log including theta ~ 0 and
// theta = pi, projection, every Jacobian against tangent-space finite differences) plus the
// paper's attitude errors and the desired-attitude construction.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "so3nmpc/lie/so3.hpp"
#include "testing/finite_diff.hpp"
#include "testing/random_so3.hpp"

namespace {

using namespace so3nmpc;
using so3nmpc::testing::jacobianRight;
using so3nmpc::testing::jacobianToSO3;
using so3nmpc::testing::randomRotation;
using so3nmpc::testing::randomRotationVector;
using so3nmpc::testing::randomUnitVector;
using so3nmpc::testing::randomVec3;
using so3nmpc::testing::uniform;

using Mat3L = Eigen::Matrix<long double, 3, 3>;

// exp(phi^) as the power series in long double: independent of Rodrigues' formula and of the
// Taylor switch, so it can referee both branches.
Mat3 expSeries(const Vec3& phi) {
  const Vec3 p = phi;
  Mat3L K;
  K << 0.0L, -static_cast<long double>(p.z()), static_cast<long double>(p.y()),
      static_cast<long double>(p.z()), 0.0L, -static_cast<long double>(p.x()),
      -static_cast<long double>(p.y()), static_cast<long double>(p.x()), 0.0L;
  Mat3L sum = Mat3L::Identity();
  Mat3L term = Mat3L::Identity();
  for (int n = 1; n < 60; ++n) {
    term = (term * K) / static_cast<long double>(n);
    sum += term;
  }
  return sum.cast<double>();
}

// The rotation by exactly pi about unit axis a: 2 a a^T - I, free of sin(pi) round-off.
Mat3 halfTurn(const Vec3& a) { return 2.0 * a * a.transpose() - Mat3::Identity(); }

Mat3 rotZ(double psi) { return so3::exp(Vec3(0.0, 0.0, psi)); }

double maxAbs(const Mat3& M) { return M.cwiseAbs().maxCoeff(); }

// Angles that straddle every branch switch of exp/log/Jacobians (theta = 1e-4) and probe the
// ends of the range.
const std::vector<double> kSmallAngles = {1e-12, 1e-9, 1e-6, 1e-4 * (1.0 - 1e-6),
                                          1e-4, 1e-4 * (1.0 + 1e-6), 1e-3};

// ---------------------------------------------------------------------------- hat / vee

TEST(So3Hat, HatTimesVectorIsCrossProduct) {
  std::mt19937 rng(1);
  for (int k = 0; k < 100; ++k) {
    const Vec3 a = randomVec3(rng, 3.0), b = randomVec3(rng, 3.0);
    EXPECT_LT((so3::hat(a) * b - a.cross(b)).norm(), 1e-14);
    EXPECT_EQ(so3::hat(a).transpose(), -so3::hat(a));
  }
}

TEST(So3Hat, VeeInvertsHatAndReadsOnlyTheSkewPart) {
  std::mt19937 rng(2);
  for (int k = 0; k < 100; ++k) {
    const Vec3 a = randomVec3(rng, 3.0);
    EXPECT_EQ(so3::vee(so3::hat(a)), a);
    Mat3 M;
    M << randomVec3(rng), randomVec3(rng), randomVec3(rng);
    const Mat3 S = M + M.transpose();  // symmetric: vee must ignore it
    EXPECT_LT((so3::vee(so3::hat(a) + S) - a).norm(), 1e-15);
  }
}

// ---------------------------------------------------------------------------- exp

TEST(So3Exp, IsARotationToMachinePrecision) {
  // Distance to SO(3) is max |sigma_i - 1| = max |lambda_i(R^T R) - 1| / 2 to first order,
  // evaluated in long double so the check's own round-off does not count. The double-precision
  // orthonormalityError() adds about 3 ulp of its own (measured worst 1.6e-15).
  std::mt19937 rng(3);
  double worst_dist = 0.0, worst_orth = 0.0, worst_det = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const Mat3 R = so3::exp(randomRotationVector(rng, 0.0, M_PI));
    const Mat3L RL = R.cast<long double>();
    const Mat3L G = RL.transpose() * RL;
    Eigen::SelfAdjointEigenSolver<Mat3L> es(G);
    const long double dev = (es.eigenvalues().array() - 1.0L).abs().maxCoeff() / 2.0L;
    worst_dist = std::max(worst_dist, static_cast<double>(dev));
    worst_orth = std::max(worst_orth, so3::orthonormalityError(R));
    worst_det = std::max(worst_det, static_cast<double>(std::abs(RL.determinant() - 1.0L)));
  }
  EXPECT_LE(worst_dist, 1e-15);
  EXPECT_LE(worst_det, 2e-15);
  EXPECT_LE(worst_orth, 2e-15);
}

TEST(So3Exp, MatchesThePowerSeriesOnBothSidesOfTheTaylorSwitch) {
  std::mt19937 rng(4);
  std::vector<double> angles = kSmallAngles;
  for (double t : {0.0, 0.1, 1.0, 2.0, 3.0, M_PI - 1e-6, M_PI}) angles.push_back(t);
  for (double t : angles) {
    for (int k = 0; k < 20; ++k) {
      const Vec3 phi = randomUnitVector(rng) * t;
      EXPECT_LT(maxAbs(so3::exp(phi) - expSeries(phi)), 1e-15) << "theta = " << t;
    }
  }
}

TEST(So3Exp, RotatesAboutItsAxisByItsAngle) {
  // exp(phi) fixes its axis and turns a perpendicular vector by |phi| (right-handed).
  const Vec3 phi(0.0, 0.0, 0.3);
  const Mat3 R = so3::exp(phi);
  EXPECT_LT((R * Vec3::UnitZ() - Vec3::UnitZ()).norm(), 1e-16);
  EXPECT_LT((R * Vec3::UnitX() - Vec3(std::cos(0.3), std::sin(0.3), 0.0)).norm(), 1e-15);
}

// ---------------------------------------------------------------------------- log

TEST(So3Log, RoundTripsRandomRotations) {
  std::mt19937 rng(5);
  for (int k = 0; k < 2000; ++k) {
    const Mat3 R = randomRotation(rng);
    const Vec3 phi = so3::log(R);
    EXPECT_LE(phi.norm(), M_PI);
    EXPECT_LT(maxAbs(so3::exp(phi) - R), 1e-14);
  }
}

TEST(So3Log, InvertsExpAwayFromPi) {
  std::mt19937 rng(6);
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 phi = randomRotationVector(rng, 0.0, M_PI - 1e-3);
    worst = std::max(worst, (so3::log(so3::exp(phi)) - phi).norm());
  }
  EXPECT_LT(worst, 1e-11);
}

TEST(So3Log, SmallAnglesKeepRelativePrecision) {
  // An acos-based log would lose every digit below theta ~ 1e-8.
  std::mt19937 rng(7);
  for (double t : kSmallAngles) {
    for (int k = 0; k < 20; ++k) {
      const Vec3 phi = randomUnitVector(rng) * t;
      const Vec3 back = so3::log(expSeries(phi));
      EXPECT_LT((back - phi).norm(), 1e-14 * t) << "theta = " << t;
    }
  }
  EXPECT_EQ(so3::log(Mat3::Identity()), Vec3::Zero());
}

TEST(So3Log, NearPiKeepsAxisAndSign) {
  std::mt19937 rng(8);
  for (double eps : {1e-3, 1e-4 * (1.0 + 1e-6), 1e-4 * (1.0 - 1e-6), 1e-6, 1e-9}) {
    for (int k = 0; k < 50; ++k) {
      const Vec3 phi = randomUnitVector(rng) * (M_PI - eps);
      const Mat3 R = so3::exp(phi);
      const Vec3 back = so3::log(R);
      EXPECT_LT((back - phi).norm(), 1e-11) << "pi - " << eps;
      EXPECT_LT(maxAbs(so3::exp(back) - R), 1e-15) << "pi - " << eps;
    }
  }
}

TEST(So3Log, ExactlyPiGivesPlusOrMinusAxisTimesPi) {
  const std::vector<Vec3> axes = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(),
                                  Vec3(1, 1, 1).normalized(), Vec3(1, -1, 0).normalized(),
                                  Vec3(-0.2, 0.3, -0.9).normalized()};
  for (const Vec3& a : axes) {
    const Mat3 R = halfTurn(a);
    ASSERT_TRUE(so3::isRotation(R, 1e-15));
    const Vec3 phi = so3::log(R);
    const double err = std::min((phi - M_PI * a).norm(), (phi + M_PI * a).norm());
    EXPECT_LT(err, 1e-14) << "axis " << a.transpose();
    EXPECT_LT(maxAbs(so3::exp(phi) - R), 1e-15) << "axis " << a.transpose();
    EXPECT_NEAR(phi.norm(), M_PI, 1e-15);
    // Documented tie-break: the axis component of largest magnitude is non-negative.
    Eigen::Index k = 0;
    phi.cwiseAbs().maxCoeff(&k);
    EXPECT_GT(phi(k), 0.0) << "axis " << a.transpose();
    // Through exp: sin(pi) = 1.2e-16 leaves a round-off skew part, and log must not trust it
    // for anything but the sign.
    const Mat3 R_exp = so3::exp(M_PI * a);
    const Vec3 phi_exp = so3::log(R_exp);
    EXPECT_LT(std::min((phi_exp - M_PI * a).norm(), (phi_exp + M_PI * a).norm()), 4e-15)
        << "axis " << a.transpose();
    EXPECT_LT(maxAbs(so3::exp(phi_exp) - R_exp), 1e-15) << "axis " << a.transpose();
  }
}

// ---------------------------------------------------------------------------- angle

TEST(So3Angle, AgreesWithTheNormOfLog) {
  std::mt19937 rng(9);
  for (int k = 0; k < 1000; ++k) {
    const Mat3 R = randomRotation(rng);
    EXPECT_NEAR(so3::angle(R), so3::log(R).norm(), 1e-14);
  }
  for (double t : kSmallAngles) {
    const Vec3 phi = Vec3(0.6, -0.8, 0.0) * t;
    EXPECT_NEAR(so3::angle(expSeries(phi)), t, 1e-15 * t) << "theta = " << t;
  }
  for (double eps : {1e-6, 1e-9}) {
    EXPECT_NEAR(so3::angle(so3::exp(Vec3(0, 0, M_PI - eps))), M_PI - eps, 1e-15);
  }
  EXPECT_EQ(so3::angle(halfTurn(Vec3::UnitY())), M_PI);
}

// ---------------------------------------------------------------------------- project

TEST(So3Project, ReturnsTheNearestRotationOfANoisyMatrix) {
  std::mt19937 rng(10);
  for (int k = 0; k < 100; ++k) {
    const Mat3 R = randomRotation(rng);
    Mat3 M = R;
    for (int i = 0; i < 9; ++i) M.data()[i] += uniform(rng, -0.05, 0.05);
    const Mat3 P = so3::project(M);
    EXPECT_LT(so3::orthonormalityError(P), 1e-14);
    EXPECT_NEAR(P.determinant(), 1.0, 1e-14);
    const double d = (M - P).norm();
    EXPECT_LE(d, (M - R).norm() + 1e-15);
    // A local minimum in every tangent direction, and better than far-away rotations.
    for (int j = 0; j < 20; ++j) {
      const Mat3 Q_near = P * so3::exp(randomRotationVector(rng, 1e-4, 1e-2));
      EXPECT_LT(d, (M - Q_near).norm());
      EXPECT_LT(d, (M - randomRotation(rng)).norm() + 1e-15);
    }
  }
}

TEST(So3Project, LeavesARotationUnchanged) {
  std::mt19937 rng(11);
  for (int k = 0; k < 100; ++k) {
    const Mat3 R = randomRotation(rng);
    EXPECT_LT(maxAbs(so3::project(R) - R), 1e-14);
  }
}

TEST(So3Project, TurnsAReflectionIntoTheNearestProperRotation) {
  std::mt19937 rng(12);
  for (int k = 0; k < 50; ++k) {
    const Mat3 U = randomRotation(rng), V = randomRotation(rng);
    // det < 0, distinct singular values 3, 2, 1: the nearest rotation flips the smallest one.
    const Mat3 M = U * Vec3(3.0, 2.0, -1.0).asDiagonal() * V.transpose();
    ASSERT_LT(M.determinant(), 0.0);
    const Mat3 P = so3::project(M);
    EXPECT_TRUE(so3::isRotation(P, 1e-14));
    EXPECT_LT(maxAbs(P - U * V.transpose()), 1e-12);
    EXPECT_NEAR((M - P).norm(), 3.0, 1e-12);  // sqrt(2^2 + 1^2 + 2^2)
  }
  // A pure reflection: every nearest rotation is at Frobenius distance 2.
  const Mat3 F = Vec3(1.0, 1.0, -1.0).asDiagonal();
  const Mat3 P = so3::project(F);
  EXPECT_TRUE(so3::isRotation(P, 1e-14));
  EXPECT_NEAR((F - P).norm(), 2.0, 1e-14);
}

TEST(So3IsRotation, RejectsNonRotations) {
  EXPECT_TRUE(so3::isRotation(Mat3::Identity()));
  EXPECT_FALSE(so3::isRotation(Mat3(Vec3(1.0, 1.0, -1.0).asDiagonal())));
  EXPECT_FALSE(so3::isRotation(1.001 * Mat3::Identity()));
  Mat3 N = Mat3::Identity();
  N(1, 2) = std::nan("");
  EXPECT_FALSE(so3::isRotation(N));
}

// ---------------------------------------------------------------------------- Jacobians

std::vector<Vec3> jacobianTestPoints(std::mt19937& rng) {
  std::vector<Vec3> pts;
  for (double t : kSmallAngles) pts.push_back(randomUnitVector(rng) * t);
  for (int k = 0; k < 30; ++k) pts.push_back(randomRotationVector(rng, 0.0, 3.0));
  pts.push_back(Vec3::Zero());
  return pts;
}

TEST(So3Jacobians, RightJacobianMatchesFiniteDifferences) {
  // exp(phi + d) = exp(phi) exp(Jr(phi) d + O(d^2)).
  std::mt19937 rng(13);
  for (const Vec3& phi : jacobianTestPoints(rng)) {
    const Eigen::MatrixXd J_fd = jacobianToSO3([](const Eigen::VectorXd& p) {
      return so3::exp(Vec3(p));
    }, phi);
    EXPECT_LT((so3::rightJacobian(phi) - J_fd).cwiseAbs().maxCoeff(), 1e-8)
        << "phi = " << phi.transpose();
  }
}

TEST(So3Jacobians, RightJacobianInverseMatchesFiniteDifferences) {
  // log(exp(phi) exp(d)) = phi + JrInv(phi) d + O(d^2).
  std::mt19937 rng(14);
  for (const Vec3& phi : jacobianTestPoints(rng)) {
    const Eigen::MatrixXd J_fd =
        jacobianRight([](const Mat3& R) { return so3::log(R); }, so3::exp(phi));
    EXPECT_LT((so3::rightJacobianInverse(phi) - J_fd).cwiseAbs().maxCoeff(), 1e-8)
        << "phi = " << phi.transpose();
  }
}

// Jr = I - b K + c K^2 and its inverse, with b, c summed as series in long double.
Mat3 rightJacobianSeries(const Vec3& phi) {
  const long double t2 = static_cast<long double>(phi.squaredNorm());
  long double b = 0.0L, c = 0.0L, term_b = 0.5L, term_c = 1.0L / 6.0L;
  for (int n = 0; n < 40; ++n) {  // b = sum (-t^2)^n/(2n+2)!, c = sum (-t^2)^n/(2n+3)!
    b += term_b;
    c += term_c;
    term_b *= -t2 / ((2.0L * n + 3.0L) * (2.0L * n + 4.0L));
    term_c *= -t2 / ((2.0L * n + 4.0L) * (2.0L * n + 5.0L));
  }
  const Mat3L K = so3::hat(phi).cast<long double>();
  const Mat3L J = Mat3L::Identity() - b * K + c * K * K;
  return J.cast<double>();
}

TEST(So3Jacobians, RightJacobianAndInverseMatchSeriesAcrossTheTaylorSwitch) {
  std::mt19937 rng(26);
  std::vector<double> angles = kSmallAngles;
  for (double t : {1e-2, 0.1, 1.0, 2.5}) angles.push_back(t);
  for (double t : angles) {
    for (int k = 0; k < 20; ++k) {
      const Vec3 phi = randomUnitVector(rng) * t;
      const Mat3 J_ref = rightJacobianSeries(phi);
      EXPECT_LT(maxAbs(so3::rightJacobian(phi) - J_ref), 1e-15) << "theta = " << t;
      const Mat3 Jinv_ref = J_ref.cast<long double>().inverse().cast<double>();
      EXPECT_LT(maxAbs(so3::rightJacobianInverse(phi) - Jinv_ref), 2e-15) << "theta = " << t;
    }
  }
}

TEST(So3Jacobians, RightJacobianIdentities) {
  std::mt19937 rng(15);
  for (const Vec3& phi : jacobianTestPoints(rng)) {
    const Mat3 Jr = so3::rightJacobian(phi);
    EXPECT_LT(maxAbs(Jr * so3::rightJacobianInverse(phi) - Mat3::Identity()), 1e-12);
    EXPECT_LT((Jr * phi - phi).norm(), 1e-15 * (1.0 + phi.norm()));  // phi is its own image
    // Jr(phi) = Jl(-phi) = Jl(phi)^T, and Jl(phi) = exp(phi) Jr(phi).
    EXPECT_LT(maxAbs(so3::exp(phi) * Jr - Jr.transpose()), 1e-14);
  }
  EXPECT_EQ(so3::rightJacobian(Vec3::Zero()), Mat3::Identity());
}

TEST(So3Jacobians, AttitudeErrorJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(16);
  for (int k = 0; k < 50; ++k) {
    const Mat3 R = randomRotation(rng), R_d = randomRotation(rng);
    const Eigen::MatrixXd J_fd =
        jacobianRight([&](const Mat3& X) { return so3::attitudeError(X, R_d); }, R);
    EXPECT_LT((so3::attitudeErrorJacobian(R, R_d) - J_fd).cwiseAbs().maxCoeff(), 1e-9);
  }
  // At R = R_d the error is the tangent itself to first order.
  const Mat3 R = randomRotation(rng);
  EXPECT_LT(maxAbs(so3::attitudeErrorJacobian(R, R) - Mat3::Identity()), 1e-15);
}

TEST(So3Jacobians, RateErrorJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(17);
  for (int k = 0; k < 50; ++k) {
    const Mat3 R = randomRotation(rng), R_d = randomRotation(rng);
    const Vec3 w = randomVec3(rng, 5.0), w_d = randomVec3(rng, 5.0);
    const Eigen::MatrixXd J_fd =
        jacobianRight([&](const Mat3& X) { return so3::rateError(X, w, R_d, w_d); }, R);
    EXPECT_LT((so3::rateErrorJacobian(R, R_d, w_d) - J_fd).cwiseAbs().maxCoeff(), 1e-8);
  }
}

// ---------------------------------------------------------------------------- e_R, e_omega

TEST(So3AttitudeError, IsSinThetaTimesAxisOfTheRelativeRotation) {
  // R = R_d exp(theta a^)  =>  e_R = sin(theta) a: the sign convention and |e_R| = sin(angle).
  std::mt19937 rng(18);
  for (int k = 0; k < 200; ++k) {
    const Mat3 R_d = randomRotation(rng);
    const Vec3 a = randomUnitVector(rng);
    const double t = uniform(rng, 0.0, M_PI);
    const Mat3 R = R_d * so3::exp(t * a);
    const Vec3 e = so3::attitudeError(R, R_d);
    EXPECT_LT((e - std::sin(t) * a).norm(), 1e-14);
    EXPECT_NEAR(e.norm(), std::sin(so3::angle(R_d.transpose() * R)), 1e-14);
  }
}

TEST(So3AttitudeError, ZeroAtTheTarget) {
  std::mt19937 rng(19);
  const Mat3 R = randomRotation(rng);
  EXPECT_LT(so3::attitudeError(R, R).norm(), 1e-15);
}

TEST(So3AttitudeError, AlsoVanishesUpsideDownTheFalseMinimumOfThePapersCost) {
  // e_R = 0 for every R = R_d exp(pi a^): the cost e_R^T Q e_R is blind to a half-turn error
  // and sin(pi - eps) = sin(eps) makes "almost upside down" look "almost right". The cost
  // alone cannot tell these apart; see docs/conventions.md.
  std::mt19937 rng(20);
  for (int k = 0; k < 50; ++k) {
    const Mat3 R_d = randomRotation(rng);
    const Vec3 a = randomUnitVector(rng);
    const Mat3 R_flip = R_d * halfTurn(a);
    EXPECT_NEAR(so3::angle(R_d.transpose() * R_flip), M_PI, 1e-7);
    EXPECT_LT(so3::attitudeError(R_flip, R_d).norm(), 1e-15);
    const double eps = 1e-3;
    const Vec3 e_near_pi = so3::attitudeError(R_d * so3::exp((M_PI - eps) * a), R_d);
    const Vec3 e_near_0 = so3::attitudeError(R_d * so3::exp(eps * a), R_d);
    EXPECT_LT((e_near_pi - e_near_0).norm(), 1e-12);
    // Its Jacobian degenerates to -a a^T there: rank 1, so it is no regular minimum.
    const Mat3 J = so3::attitudeErrorJacobian(R_flip, R_d);
    EXPECT_LT(maxAbs(J + a * a.transpose()), 1e-14);
  }
}

TEST(So3RateError, ZeroWhenTrackingAndRotatesTheDesiredRate) {
  std::mt19937 rng(21);
  const Mat3 R = randomRotation(rng);
  const Vec3 w = randomVec3(rng, 2.0);
  EXPECT_LT(so3::rateError(R, w, R, w).norm(), 1e-15);
  // The desired rate lives in the desired body frame: with R_d = R exp(a), e_w = w - exp(a) w_d.
  const Vec3 a = randomVec3(rng, 1.0), w_d = randomVec3(rng, 2.0);
  const Mat3 R_d = R * so3::exp(a);
  EXPECT_LT((so3::rateError(R, w, R_d, w_d) - (w - so3::exp(a) * w_d)).norm(), 1e-14);
}

// ---------------------------------------------------------------------------- desiredAttitude

TEST(So3DesiredAttitude, VerticalThrustGivesExactlyTheHeading) {
  for (double psi = -3.1; psi <= 3.15; psi += 0.1) {
    for (double up : {+1.0, -1.0}) {
      const Mat3 R = so3::desiredAttitude(Vec3(0, 0, up * 15.0), psi);
      EXPECT_TRUE(so3::isRotation(R, 1e-14));
      EXPECT_LT((R.col(2) - Vec3(0, 0, up)).norm(), 1e-15);
      EXPECT_NEAR(so3::wrapAngle(so3::heading(R) - psi), 0.0, 1e-14) << "psi " << psi;
    }
    EXPECT_LT(maxAbs(so3::desiredAttitude(Vec3(0, 0, 15.0), psi) - rotZ(psi)), 1e-15);
  }
}

TEST(So3DesiredAttitude, ThrustTiltedAlongTheHeadingKeepsB1InItsVerticalPlane) {
  // T in the vertical plane through b1c = [cos psi, sin psi, 0] (pitching along the heading):
  // b1d stays in that plane and heading(R_d) = psi.
  std::mt19937 rng(22);
  for (int k = 0; k < 200; ++k) {
    const double psi = uniform(rng, -M_PI, M_PI);
    const double pitch = uniform(rng, -1.5, 1.5);
    const Vec3 b1c(std::cos(psi), std::sin(psi), 0.0);
    const Vec3 b2c(-std::sin(psi), std::cos(psi), 0.0);
    const Vec3 T = 10.0 * (std::sin(pitch) * b1c + std::cos(pitch) * Vec3::UnitZ());
    const Mat3 R = so3::desiredAttitude(T, psi);
    EXPECT_LT(std::abs(R.col(0).dot(b2c)), 1e-14);
    EXPECT_GT(R.col(0).dot(b1c), 0.0);
    EXPECT_NEAR(so3::wrapAngle(so3::heading(R) - psi), 0.0, 1e-13);
  }
}

TEST(So3DesiredAttitude, GeneralThrustProjectsB1cOntoThePlaneNormalToB3) {
  // The construction of Lee et al. (and RotorS): b2d is normal to both b3d and b1c, so b1c lies
  // in the b1d-b3d plane and b1d is b1c's projection onto the plane normal to b3d. Under a
  // sideways tilt the ZYX yaw of R_d therefore differs from psi (docs/conventions.md).
  std::mt19937 rng(23);
  for (int k = 0; k < 500; ++k) {
    const double psi = uniform(rng, -M_PI, M_PI);
    Vec3 T = randomVec3(rng, 10.0);
    T.z() = std::abs(T.z()) + 1.0;
    const Mat3 R = so3::desiredAttitude(T, psi);
    const Vec3 b1c(std::cos(psi), std::sin(psi), 0.0);
    EXPECT_TRUE(so3::isRotation(R, 1e-14));
    EXPECT_LT((R.col(2) - T.normalized()).norm(), 1e-15);
    EXPECT_LT(std::abs(R.col(1).dot(b1c)), 1e-14);
    const Vec3 proj = (b1c - R.col(2) * R.col(2).dot(b1c)).normalized();
    EXPECT_LT((R.col(0) - proj).norm(), 1e-13);
  }
}

TEST(So3DesiredAttitude, HandComputedDiagonalTilt) {
  // T = (1, 1, 1), psi = 0: b3 = (1,1,1)/sqrt3, b1 = (2,-1,-1)/sqrt6, b2 = (0,1,-1)/sqrt2.
  const Mat3 R = so3::desiredAttitude(Vec3(1, 1, 1), 0.0);
  EXPECT_LT((R.col(0) - Vec3(2, -1, -1) / std::sqrt(6.0)).norm(), 1e-15);
  EXPECT_LT((R.col(1) - Vec3(0, 1, -1) / std::sqrt(2.0)).norm(), 1e-15);
  EXPECT_LT((R.col(2) - Vec3(1, 1, 1) / std::sqrt(3.0)).norm(), 1e-15);
  // Its ZYX yaw is atan2(-1, 2), not 0: Lee's b1d is not in the vertical plane through b1c.
  EXPECT_NEAR(so3::heading(R), std::atan2(-1.0, 2.0), 1e-15);
}

TEST(So3DesiredAttitude, NoThrustGivesLevelAttitudeAtTheHeading) {
  for (double psi : {-2.0, 0.0, 0.7, M_PI}) {
    for (const Vec3& T : {Vec3(Vec3::Zero()), Vec3(1e-7, -1e-7, 0.0), Vec3(0.0, 0.0, -5e-7)}) {
      const Mat3 R = so3::desiredAttitude(T, psi);
      EXPECT_LT(maxAbs(R - rotZ(psi)), 1e-15) << "T " << T.transpose() << " psi " << psi;
    }
    // A caller-chosen threshold: 0.5 N counts as no thrust when min_thrust = 1 N.
    EXPECT_LT(maxAbs(so3::desiredAttitude(Vec3(0.5, 0, 0), psi, 1.0) - rotZ(psi)), 1e-15);
  }
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_LT(maxAbs(so3::desiredAttitude(Vec3(std::nan(""), 0, 1), 0.3) - rotZ(0.3)), 1e-15);
  EXPECT_LT(maxAbs(so3::desiredAttitude(Vec3(inf, 0, 1), 0.3) - rotZ(0.3)), 1e-15);
}

TEST(So3DesiredAttitude, ThrustAlongTheHeadingKeepsTheSideAxis) {
  // T parallel to b1c: b2d = b2c = [-sin psi, cos psi, 0] and b1d = b2c x b3d = -e3 (thrust
  // along +b1c) or +e3 (along -b1c).
  for (double psi : {-2.5, -0.3, 0.0, 1.0, M_PI}) {
    const Vec3 b1c(std::cos(psi), std::sin(psi), 0.0);
    const Vec3 b2c(-std::sin(psi), std::cos(psi), 0.0);
    for (double s : {+1.0, -1.0}) {
      const Mat3 R = so3::desiredAttitude(s * 12.0 * b1c, psi);
      EXPECT_TRUE(so3::isRotation(R, 1e-14));
      EXPECT_LT((R.col(2) - s * b1c).norm(), 1e-15);
      EXPECT_LT((R.col(1) - b2c).norm(), 1e-15);
      EXPECT_LT((R.col(0) + s * Vec3::UnitZ()).norm(), 1e-15);
    }
    // The rule is the limit of the regular case as the thrust tips down onto b1c from above.
    const double eps = 1e-4;
    const Mat3 R_lim = so3::desiredAttitude(b1c, psi);
    const Mat3 R_above = so3::desiredAttitude(b1c + eps * Vec3::UnitZ(), psi);
    EXPECT_LT(maxAbs(R_above - R_lim), 2.0 * eps);
  }
}

TEST(So3DesiredAttitude, RandomThrustAndHeadingAlwaysGiveARotation) {
  std::mt19937 rng(24);
  for (int k = 0; k < 5000; ++k) {
    const Vec3 T = randomVec3(rng, 30.0);
    const double psi = uniform(rng, -10.0, 10.0);
    const Mat3 R = so3::desiredAttitude(T, psi);
    ASSERT_TRUE(so3::isRotation(R, 1e-13)) << "T " << T.transpose() << " psi " << psi;
    EXPECT_LT((R.col(2) - T.normalized()).norm(), 1e-14);
  }
}

// ---------------------------------------------------------------------------- heading, wrap

TEST(So3Heading, InvertsAYawRotationAndIgnoresRollAndPitch) {
  for (double psi = -3.1; psi <= 3.1; psi += 0.05) {
    EXPECT_NEAR(so3::heading(rotZ(psi)), psi, 1e-14);
    // ZYX: R = Rz(psi) Ry(pitch) Rx(roll) has yaw psi for |pitch| < pi/2.
    const Mat3 R = rotZ(psi) * so3::exp(Vec3(0, 0.4, 0)) * so3::exp(Vec3(-0.7, 0, 0));
    EXPECT_NEAR(so3::heading(R), psi, 1e-14);
  }
}

TEST(So3WrapAngle, MapsIntoHalfOpenIntervalMinusPiToPi) {
  EXPECT_NEAR(so3::wrapAngle(0.1 + 4.0 * M_PI), 0.1, 1e-14);
  EXPECT_NEAR(so3::wrapAngle(-0.1 - 6.0 * M_PI), -0.1, 1e-14);
  EXPECT_DOUBLE_EQ(so3::wrapAngle(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(so3::wrapAngle(-M_PI), M_PI);
  EXPECT_DOUBLE_EQ(so3::wrapAngle(3.0 * M_PI), M_PI);
  for (double a = -20.0; a < 20.0; a += 0.37) {
    const double w = so3::wrapAngle(a);
    EXPECT_GT(w, -M_PI);
    EXPECT_LE(w, M_PI);
    EXPECT_NEAR(std::remainder(w - a, 2.0 * M_PI), 0.0, 1e-13);
  }
}

// ---------------------------------------------------------------------------- test helpers

TEST(TestingRandomRotation, IsUniformOnSO3AndReproducible) {
  // Haar measure: E[R] = 0, and the angle has density (1 - cos t)/pi, so
  // P(angle < pi/2) = (pi/2 - 1)/pi.
  std::mt19937 rng(25);
  const int n = 20000;
  Mat3 mean = Mat3::Zero();
  int below = 0;
  for (int k = 0; k < n; ++k) {
    const Mat3 R = randomRotation(rng);
    ASSERT_TRUE(so3::isRotation(R, 1e-14));
    mean += R / n;
    if (so3::angle(R) < M_PI / 2) ++below;
  }
  EXPECT_LT(maxAbs(mean), 0.025);  // each entry has std 1/sqrt(3n) = 0.004
  EXPECT_NEAR(static_cast<double>(below) / n, (M_PI / 2 - 1.0) / M_PI, 0.015);
  std::mt19937 a(7), b(7);
  EXPECT_EQ(randomRotation(a), randomRotation(b));
}

TEST(TestingFiniteDiff, ManifoldJacobiansOfKnownMaps) {
  std::mt19937 rng(27);
  const Mat3 R = randomRotation(rng);
  const Vec3 phi = randomRotationVector(rng, 0.1, 2.0);
  // G(R) = R exp(phi): log(exp(-phi) exp(d) exp(phi)) = exp(-phi) d.
  const Eigen::MatrixXd J1 = so3nmpc::testing::jacobianSO3ToSO3(
      [&](const Mat3& X) { return Mat3(X * so3::exp(phi)); }, R);
  EXPECT_LT((J1 - so3::exp(phi).transpose()).cwiseAbs().maxCoeff(), 1e-9);
  // G(R) = R^T: log(R exp(-d) R^T) = -R d.
  const Eigen::MatrixXd J2 = so3nmpc::testing::jacobianSO3ToSO3(
      [](const Mat3& X) { return Mat3(X.transpose()); }, R);
  EXPECT_LT((J2 + R).cwiseAbs().maxCoeff(), 1e-9);
  // g(R) = R v (Euclidean output): d(R exp(d) v) = -R v^ d.
  const Vec3 v = randomVec3(rng);
  const Eigen::MatrixXd J3 = jacobianRight([&](const Mat3& X) { return Vec3(X * v); }, R);
  EXPECT_LT((J3 + R * so3::hat(v)).cwiseAbs().maxCoeff(), 1e-9);
  // G(x) = exp(x) at 0 has the identity as its tangent map.
  const Eigen::MatrixXd J4 = jacobianToSO3(
      [](const Eigen::VectorXd& x) { return so3::exp(Vec3(x)); }, Eigen::VectorXd(Vec3::Zero()));
  EXPECT_LT((J4 - Eigen::MatrixXd::Identity(3, 3)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(TestingFiniteDiff, EuclideanJacobianOfAKnownFunction) {
  const auto f = [](const Eigen::VectorXd& x) {
    return Eigen::Vector2d(x(0) * x(1), std::sin(x(2)));
  };
  const Eigen::Vector3d x(2.0, -3.0, 0.5);
  Eigen::Matrix<double, 2, 3> J;
  J << -3.0, 2.0, 0.0, 0.0, 0.0, std::cos(0.5);
  EXPECT_LT((so3nmpc::testing::jacobian(f, x) - J).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
