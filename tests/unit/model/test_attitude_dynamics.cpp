// Rotational dynamics on X = [b1 b2 b3 omega]: packing, the vector field against independent
// references (d/dt R exp(t w^), Euler's equations), and both Jacobians against finite
// differences at random states.
#include <gtest/gtest.h>

#include <random>

#include "so3nmpc/model/attitude_dynamics.hpp"
#include "testing/alloc_counter.hpp"
#include "testing/finite_diff.hpp"
#include "testing/random_so3.hpp"

namespace {

using namespace so3nmpc;
using so3nmpc::testing::randomRotation;
using so3nmpc::testing::randomVec3;
using so3nmpc::testing::scaledMaxError;
using so3nmpc::testing::uniform;

Vec12 dynamics(const Vehicle& v, const Vec12& x, const RotorVec& f) {
  Vec12 xdot;
  attitudeDynamics(v, x, f, &xdot);
  return xdot;
}

RotorVec randomThrusts(std::mt19937& rng, const Vehicle& v) {
  RotorVec f(v.rotorCount());
  for (int i = 0; i < f.size(); ++i) f(i) = uniform(rng, v.params().f_min_N, v.params().f_max_N);
  return f;
}

TEST(AttitudeState, PacksColumnsB1B2B3ThenRate) {
  std::mt19937 rng(1);
  const Mat3 R = randomRotation(rng);
  const Vec3 w = randomVec3(rng, 2.0);
  const Vec12 x = packAttitude(R, w);
  EXPECT_EQ(Vec3(x.segment<3>(0)), R.col(0));
  EXPECT_EQ(Vec3(x.segment<3>(3)), R.col(1));
  EXPECT_EQ(Vec3(x.segment<3>(6)), R.col(2));
  EXPECT_EQ(Vec3(x.segment<3>(9)), w);
  EXPECT_EQ(attitudeOf(x), R);
  EXPECT_EQ(rateOf(x), w);
}

TEST(AttitudeDynamics, RotationPartIsTheDerivativeOfRExpTOmega) {
  // Independent of R_dot = R w^: central difference of the exact flow R exp(t w^) at t = 0.
  const Vehicle v(fireflyParams());
  std::mt19937 rng(2);
  const RotorVec hover = RotorVec::Constant(6, v.hoverThrustPerRotor());
  for (int k = 0; k < 50; ++k) {
    const Mat3 R = randomRotation(rng);
    const Vec3 w = randomVec3(rng, 4.0);
    const double h = 1e-6;
    const Mat3 Rdot_fd = (R * so3::exp(h * w) - R * so3::exp(-h * w)) / (2.0 * h);
    const Vec12 xdot = dynamics(v, packAttitude(R, w), hover);
    EXPECT_LT((attitudeOf(xdot) - Rdot_fd).cwiseAbs().maxCoeff(), 1e-8);
  }
}

TEST(AttitudeDynamics, TorqueFreeRateFollowsEulersEquations) {
  // Equal thrusts give zero moment: J w_dot = -w x J w, componentwise for diagonal J.
  const Vehicle v(fireflyParams());
  const double Jx = 0.0348, Jy = 0.0459, Jz = 0.0978;
  std::mt19937 rng(3);
  const RotorVec hover = RotorVec::Constant(6, v.hoverThrustPerRotor());
  for (int k = 0; k < 50; ++k) {
    const Vec3 w = randomVec3(rng, 5.0);
    const Vec3 expected((Jy - Jz) / Jx * w.y() * w.z(), (Jz - Jx) / Jy * w.z() * w.x(),
                        (Jx - Jy) / Jz * w.x() * w.y());
    const Vec12 xdot = dynamics(v, packAttitude(randomRotation(rng), w), hover);
    EXPECT_LT((rateOf(xdot) - expected).norm(), 1e-12);
  }
}

TEST(AttitudeDynamics, SingleRotorStepAcceleratesWithTheAllocationsSigns) {
  // At rest, +1 N on rotor 0 (front-left, CCW): w_dot = J^-1 (l/2, -l cos30, -k_m).
  const Vehicle v(fireflyParams());
  RotorVec f = RotorVec::Constant(6, v.hoverThrustPerRotor());
  f(0) += 1.0;
  const Vec12 xdot = dynamics(v, packAttitude(Mat3::Identity(), Vec3::Zero()), f);
  const Vec3 expected(0.215 * 0.5 / 0.0348, -0.215 * std::sqrt(3.0) / 2.0 / 0.0459,
                      -0.0365 / 0.0978);
  EXPECT_LT((rateOf(xdot) - expected).norm(), 1e-12);
  EXPECT_EQ(attitudeOf(xdot), Mat3::Zero());
}

class AttitudeJacobians : public ::testing::TestWithParam<int> {};

TEST_P(AttitudeJacobians, MatchFiniteDifferencesAtRandomStates) {
  const Vehicle v(fireflyParams());
  std::mt19937 rng(static_cast<unsigned>(100 + GetParam()));
  const Vec12 x = packAttitude(randomRotation(rng), randomVec3(rng, 6.0));
  const RotorVec f = randomThrusts(rng, v);

  Vec12 xdot;
  Mat12 dfdx;
  Mat12xU dfdu;
  attitudeDynamics(v, x, f, &xdot, &dfdx, &dfdu);
  EXPECT_LT((xdot - dynamics(v, x, f)).norm(), 1e-15);  // Jacobians do not disturb x_dot

  // The 12-element embedding is Euclidean: perturb every entry, orthonormal or not.
  const Eigen::MatrixXd dfdx_fd = so3nmpc::testing::jacobian(
      [&](const Eigen::VectorXd& xx) { return Eigen::VectorXd(dynamics(v, Vec12(xx), f)); }, x);
  EXPECT_LT(scaledMaxError(dfdx, dfdx_fd), 1e-8) << "dfdx\n" << dfdx - dfdx_fd;

  const Eigen::VectorXd f0 = f;
  const Eigen::MatrixXd dfdu_fd = so3nmpc::testing::jacobian(
      [&](const Eigen::VectorXd& ff) {
        return Eigen::VectorXd(dynamics(v, x, RotorVec(ff)));
      },
      f0);
  ASSERT_EQ(dfdu.rows(), 12);
  ASSERT_EQ(dfdu.cols(), 6);
  EXPECT_LT(scaledMaxError(dfdu, dfdu_fd), 1e-9) << "dfdu\n" << dfdu - dfdu_fd;
}

INSTANTIATE_TEST_SUITE_P(RandomStates, AttitudeJacobians, ::testing::Range(0, 20));

TEST(AttitudeDynamics, RateJacobianMatchesFiniteDifferences) {
  const Vehicle v(fireflyParams());
  std::mt19937 rng(4);
  for (int k = 0; k < 20; ++k) {
    const Vec3 w = randomVec3(rng, 6.0);
    const Vec3 M = randomVec3(rng, 0.5);
    const Eigen::MatrixXd J_fd = so3nmpc::testing::jacobian(
        [&](const Eigen::VectorXd& ww) {
          return Eigen::VectorXd(angularAcceleration(v, Vec3(ww), M));
        },
        Eigen::VectorXd(w));
    EXPECT_LT(scaledMaxError(angularAccelerationRateJacobian(v, w), J_fd), 1e-8);
  }
}

TEST(AttitudeDynamics, OnlyTheRequestedOutputsAreWrittenAndNothingAllocates) {
  const Vehicle v(fireflyParams());
  std::mt19937 rng(5);
  const Vec12 x = packAttitude(randomRotation(rng), randomVec3(rng, 2.0));
  const RotorVec f = randomThrusts(rng, v);
  Vec12 xdot;
  Mat12 dfdx;
  Mat12xU dfdu(12, 6);
  dfdx.setConstant(7.0);
  dfdu.setConstant(7.0);
  {
    so3nmpc::testing::AllocationGuard guard;
    attitudeDynamics(v, x, f, &xdot);
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_EQ(dfdx(0, 0), 7.0);
  so3nmpc::testing::AllocationGuard guard;
  attitudeDynamics(v, x, f, &xdot, &dfdx, &dfdu);
  attitudeDynamics(v, x, f, nullptr, &dfdx, nullptr);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_NE(dfdx(0, 0), 7.0);
}

}  // namespace
