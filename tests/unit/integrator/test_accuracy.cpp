// Order of accuracy, staying on SO(3), and conservation of world angular momentum and energy.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "so3nmpc/integrator/attitude_integrator.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"

using namespace so3nmpc;

namespace {

const IntegratorSettings kCg3{IntegratorType::kCrouchGrossman3, ExpMethod::kRodrigues, 1};
const IntegratorSettings kCg3Truncated{IntegratorType::kCrouchGrossman3,
                                       ExpMethod::kTruncatedSeries, 1};
const IntegratorSettings kRk4{IntegratorType::kRk4, ExpMethod::kRodrigues, 1};

Vec12 integrate(const AttitudeIntegrator& I, Vec12 x, const RotorVec& f, double T, int steps) {
  for (int i = 0; i < steps; ++i) {
    Vec12 y;
    EXPECT_TRUE(I.step(x, f, T / steps, &y));
    x = y;
  }
  return x;
}

// Firefly with a symmetric-top inertia diag(I1, I1, I3).
VehicleParams symmetricTopParams() {
  VehicleParams p = fireflyParams();
  p.name = "symmetric_top";
  p.inertia_kgm2 = Vec3(0.04, 0.04, 0.09).asDiagonal();
  return p;
}

// Torque-free symmetric top: omega(t) = Rz(lambda t) omega0 with lambda = (I3 - I1)/I1 omega3,
// and R(t) = R0 exp(t (omega0 + lambda e3)^) exp(-lambda t e3^) solves R_dot = R omega^.
Vec12 symmetricTopExact(const Vec12& x0, double I1, double I3, double t) {
  const Vec3 w0 = rateOf(x0);
  const double lambda = (I3 - I1) / I1 * w0.z();
  const Mat3 R = attitudeOf(x0) * so3::exp(t * (w0 + lambda * Vec3::UnitZ())) *
                 so3::exp(-lambda * t * Vec3::UnitZ());
  return packAttitude(R, so3::exp(lambda * t * Vec3::UnitZ()) * w0);
}

// log2 of successive error ratios for steps = N, 2N, 4N (the last two pairs).
std::array<double, 2> observedOrders(const AttitudeIntegrator& I, const Vec12& x0,
                                     const RotorVec& f, double T, int N, const Vec12& reference) {
  const double e1 = (integrate(I, x0, f, T, N) - reference).norm();
  const double e2 = (integrate(I, x0, f, T, 2 * N) - reference).norm();
  const double e3 = (integrate(I, x0, f, T, 4 * N) - reference).norm();
  return {std::log2(e1 / e2), std::log2(e2 / e3)};
}

}  // namespace

TEST(Accuracy, SymmetricTopExactSolutionIsASolution) {
  // Guards the reference itself: its time derivative must satisfy the dynamics.
  const Vehicle v(symmetricTopParams());
  const Vec12 x0 = packAttitude(so3::exp(Vec3(0.3, -0.5, 0.8)), Vec3(4.0, -3.0, 6.0));
  const double t = 0.37, dt = 1e-5;
  const Vec12 x = symmetricTopExact(x0, 0.04, 0.09, t);
  const Vec12 fd = (symmetricTopExact(x0, 0.04, 0.09, t + dt) -
                    symmetricTopExact(x0, 0.04, 0.09, t - dt)) / (2.0 * dt);
  Vec12 xdot;
  attitudeDynamics(v, x, RotorVec::Zero(6), &xdot);
  EXPECT_LT((fd - xdot).norm(), 1e-7);
}

TEST(Accuracy, OrderAgainstExactSymmetricTop) {
  const Vehicle v(symmetricTopParams());
  const Vec12 x0 = packAttitude(so3::exp(Vec3(0.3, -0.5, 0.8)), Vec3(4.0, -3.0, 6.0));
  const double T = 1.0;
  const Vec12 exact = symmetricTopExact(x0, 0.04, 0.09, T);
  const RotorVec f = RotorVec::Zero(6);
  for (const IntegratorSettings& s : {kCg3, kCg3Truncated}) {
    const auto p = observedOrders(AttitudeIntegrator(v, s), x0, f, T, 50, exact);
    for (double o : p) {
      EXPECT_GE(o, 2.7) << toString(s.exp);
      EXPECT_LE(o, 3.3) << toString(s.exp);
    }
  }
  const auto p = observedOrders(AttitudeIntegrator(v, kRk4), x0, f, T, 50, exact);
  for (double o : p) {
    EXPECT_GE(o, 3.7);
    EXPECT_LE(o, 4.3);
  }
}

TEST(Accuracy, OrderWithThrustAgainstFineReference) {
  // Asymmetric inertia, unequal thrusts (net moment on all three axes), |omega0| ~ 9 rad/s.
  // Reference: RK4 with 20000 steps, whose own error (~1e-14) is far below the errors compared.
  const Vehicle v(fireflyParams());
  RotorVec f(6);
  f << 3.0, 1.5, 2.0, 3.5, 2.2, 4.0;
  const Vec12 x0 = packAttitude(so3::exp(Vec3(0.3, -0.5, 0.8)), Vec3(5.0, -7.0, 3.0));
  const double T = 1.0;
  const Vec12 reference = integrate(AttitudeIntegrator(v, kRk4), x0, f, T, 20000);
  for (const IntegratorSettings& s : {kCg3, kCg3Truncated}) {
    const auto p = observedOrders(AttitudeIntegrator(v, s), x0, f, T, 50, reference);
    for (double o : p) {
      EXPECT_GE(o, 2.7) << toString(s.exp);
      EXPECT_LE(o, 3.3) << toString(s.exp);
    }
  }
  const auto p = observedOrders(AttitudeIntegrator(v, kRk4), x0, f, T, 50, reference);
  for (double o : p) {
    EXPECT_GE(o, 3.7);
    EXPECT_LE(o, 4.3);
  }
}

TEST(Accuracy, SubstepsEqualSmallerSteps) {
  const Vehicle v(fireflyParams());
  const RotorVec f = RotorVec::LinSpaced(6, 1.0, 4.0);
  const Vec12 x0 = packAttitude(so3::exp(Vec3(1.0, 0.2, -0.4)), Vec3(8.0, -2.0, 5.0));
  const AttitudeIntegrator one(v, kCg3);
  const AttitudeIntegrator four(v, {IntegratorType::kCrouchGrossman3, ExpMethod::kRodrigues, 4});
  Vec12 y;
  ASSERT_TRUE(four.step(x0, f, 0.02, &y));
  EXPECT_LT((y - integrate(one, x0, f, 0.02, 4)).norm(), 1e-14);
}

TEST(Invariants, Cg3RodriguesStaysOnSo3) {
  // 10^4 steps of 5 ms (50 s) of tumbling at |omega| in [11.7, 12.4] rad/s, balanced thrust.
  const Vehicle v(fireflyParams());
  const AttitudeIntegrator I(v, kCg3);
  const RotorVec f = RotorVec::Constant(6, v.hoverThrustPerRotor());
  const Vec12 x = integrate(I, packAttitude(so3::exp(Vec3(0.3, -0.5, 0.8)), Vec3(10, -4, 6)),
                            f, 50.0, 10000);
  ASSERT_TRUE(x.allFinite());
  EXPECT_LT(so3::orthonormalityError(attitudeOf(x)), 1e-12);
  EXPECT_NEAR(attitudeOf(x).determinant(), 1.0, 1e-12);
}

TEST(Invariants, Rk4DriftsOffSo3) {
  // Same run with RK4 on the embedding: R leaves SO(3) by its local truncation error.
  const Vehicle v(fireflyParams());
  const RotorVec f = RotorVec::Constant(6, v.hoverThrustPerRotor());
  const Vec12 x0 = packAttitude(so3::exp(Vec3(0.3, -0.5, 0.8)), Vec3(10, -4, 6));
  const AttitudeIntegrator rk4(v, kRk4);
  Vec12 one;
  ASSERT_TRUE(rk4.step(x0, f, 5e-3, &one));
  const double per_step = so3::orthonormalityError(attitudeOf(one));
  // The local error of RK4 on R_dot = R omega^ is O((h|omega|)^5): 7e-9 at h|omega| = 0.06.
  EXPECT_GT(per_step, 1e-9);
  EXPECT_LT(per_step, 1e-7);
  // The defect accumulates roughly linearly: 9e-6 after 50 s.
  const Vec12 x = integrate(rk4, x0, f, 50.0, 10000);
  const double drift = so3::orthonormalityError(attitudeOf(x));
  EXPECT_GT(drift, 1e-6);
  EXPECT_LT(drift, 1e-4);
  const double cg3 =
      so3::orthonormalityError(attitudeOf(integrate(AttitudeIntegrator(v, kCg3), x0, f, 50.0, 10000)));
  EXPECT_GT(drift, 1e3 * cg3);
}

TEST(Invariants, TruncatedSeriesDefectPerStep) {
  // Each CG3 step with the cubic series leaves SO(3) by about sum_j (h b_j |omega|)^4 / 12
  // = 0.347 (h |omega|)^4 (three stage exponentials, see docs/integrator.md).
  const Vehicle v(fireflyParams());
  const AttitudeIntegrator I(v, kCg3Truncated);
  const RotorVec f = RotorVec::Constant(6, v.hoverThrustPerRotor());
  const double coeff = (std::pow(13.0 / 51.0, 4) + std::pow(2.0 / 3.0, 4) +
                        std::pow(24.0 / 17.0, 4)) / 12.0;
  for (double h : {1e-3, 5e-3}) {
    for (double w : {2.0, 10.0}) {
      Vec12 y;
      ASSERT_TRUE(I.step(packAttitude(Mat3::Identity(), Vec3(0.0, 0.0, w)), f, h, &y));
      const Mat3 R = attitudeOf(y);
      const double defect = (R.transpose() * R - Mat3::Identity()).norm() / std::sqrt(2.0);
      EXPECT_NEAR(defect, coeff * std::pow(h * w, 4), 0.02 * coeff * std::pow(h * w, 4))
          << "h=" << h << " w=" << w;
    }
  }
}

TEST(Invariants, TorqueFreeMotionConservesMomentumAndEnergy) {
  // World angular momentum R J omega and kinetic energy are invariants of the exact flow; the
  // integrators keep them to their accuracy, shrinking by ~2^p when h halves.
  const Vehicle v(fireflyParams());
  const Mat3& J = v.inertia();
  const Mat3 R0 = so3::exp(Vec3(0.3, -0.5, 0.8));
  const Vec3 w0(3.0, -2.0, 5.0);
  const Vec12 x0 = packAttitude(R0, w0);
  const Vec3 L0 = R0 * J * w0;
  const double E0 = 0.5 * w0.dot(J * w0);
  const RotorVec f = RotorVec::Zero(6);
  struct Case {
    IntegratorSettings s;
    double bound;
    double min_ratio;
  };
  for (const Case& c : {Case{kCg3, 1e-6, 6.0}, Case{kCg3Truncated, 2e-6, 6.0},
                        Case{kRk4, 5e-10, 12.0}}) {
    const AttitudeIntegrator I(v, c.s);
    double prev_L = 0.0, prev_E = 0.0;
    for (int steps : {1000, 2000}) {
      const Vec12 x = integrate(I, x0, f, 2.0, steps);
      const double dL = (attitudeOf(x) * J * rateOf(x) - L0).norm() / L0.norm();
      const double dE = std::abs(0.5 * rateOf(x).dot(J * rateOf(x)) - E0) / E0;
      EXPECT_LT(dL, c.bound) << toString(c.s.type) << " " << toString(c.s.exp);
      EXPECT_LT(dE, c.bound) << toString(c.s.type) << " " << toString(c.s.exp);
      if (prev_L > 0.0) {
        EXPECT_GT(prev_L / dL, c.min_ratio);
        EXPECT_GT(prev_E / dE, c.min_ratio);
      }
      prev_L = dL;
      prev_E = dE;
    }
  }
}
