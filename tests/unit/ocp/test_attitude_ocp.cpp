// The OCP definition: residual values against the SO(3) toolkit, every Jacobian against central
// differences (in the embedding and along the manifold), constraint rows, bounds, penalties,
// parameter checks and settings validation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "so3nmpc/ocp/attitude_ocp.hpp"
#include "testing/alloc_counter.hpp"
#include "testing/finite_diff.hpp"
#include "testing/random_so3.hpp"

using namespace so3nmpc;
using namespace so3nmpc::ocp;
using so3nmpc::testing::randomRotation;
using so3nmpc::testing::randomVec3;
using so3nmpc::testing::scaledMaxError;

namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

NodeParams randomParams(const AttitudeOcp& ocp, std::mt19937& rng, bool free_heading) {
  NodeParams p = ocp.hoverParams(14.0);
  p.R_d = randomRotation(rng);
  p.omega_d = randomVec3(rng, 3.0);
  p.thrust_N = 12.0 + so3nmpc::testing::uniform(rng, 0.0, 6.0);
  for (int i = 0; i < ocp.nu(); ++i) p.u_ss(i) = so3nmpc::testing::uniform(rng, 1.0, 4.0);
  p.free_heading = free_heading;
  return p;
}

RotorVec randomThrusts(const AttitudeOcp& ocp, std::mt19937& rng) {
  RotorVec u(ocp.nu());
  for (int i = 0; i < ocp.nu(); ++i) u(i) = so3nmpc::testing::uniform(rng, 0.0, 6.0);
  return u;
}

class OcpTest : public ::testing::Test {
 protected:
  AttitudeOcp ocp{firefly(), OcpSettings{}};
};

TEST_F(OcpTest, DimensionsFollowTheSettingsAndTheVehicle) {
  EXPECT_EQ(ocp.N(), 10);
  EXPECT_NEAR(ocp.dt(), 0.005, 1e-15);
  EXPECT_EQ(ocp.nu(), 6);
  EXPECT_EQ(ocp.ndx(), 12);
  EXPECT_EQ(ocp.stageResidualSize(), 13);
  EXPECT_EQ(ocp.constraintCount(0), 0);
  for (int k = 1; k < ocp.N(); ++k) EXPECT_EQ(ocp.constraintCount(k), 3);
  EXPECT_EQ(ocp.constraintCount(ocp.N()), 4);
  // omega_max defaults to the vehicle's gyro range (1000 deg/s for the Firefly).
  EXPECT_NEAR(ocp.omegaMax().x(), 1000.0 * M_PI / 180.0, 1e-12);

  OcpSettings s;
  s.num_intervals = 20;
  s.horizon_s = 0.1;
  s.state_space = StateSpaceKind::kTangent;
  s.terminal_cone = false;
  s.omega_max_rad_s = Vec3(5.0, 0.0, 3.0);
  AttitudeOcp o(firefly(), s);
  EXPECT_NEAR(o.dt(), 0.005, 1e-15);
  EXPECT_EQ(o.ndx(), 6);
  EXPECT_EQ(o.constraintCount(20), 3);
  EXPECT_LT((o.omegaMax() - Vec3(5.0, 1000.0 * M_PI / 180.0, 3.0)).norm(), 1e-12);
}

TEST_F(OcpTest, ResidualValuesAreThePapersErrors) {
  std::mt19937 rng(1);
  const OcpWeights& w = ocp.settings().weights;
  for (int t = 0; t < 20; ++t) {
    const NodeParams p = randomParams(ocp, rng, false);
    const Mat3 R = randomRotation(rng);
    const Vec3 omega = randomVec3(rng, 4.0);
    const RotorVec u = randomThrusts(ocp, rng);
    StageResidual r;
    ocp.stageResidual(p, packAttitude(R, omega), u, &r);
    ASSERT_EQ(r.size(), 13);
    const Vec3 eR = so3::attitudeError(R, p.R_d);
    const Vec3 ew = so3::rateError(R, omega, p.R_d, p.omega_d);
    EXPECT_LT((r.head<3>() - w.Q_R.cwiseSqrt().cwiseProduct(eR)).norm(), 1e-12);
    EXPECT_LT((r.segment<3>(3) - w.Q_omega.cwiseSqrt().cwiseProduct(ew)).norm(), 1e-12);
    EXPECT_NEAR(r(6), std::sqrt(w.Q_T) * (u.sum() - p.thrust_N), 1e-12);
    EXPECT_LT((r.tail(6) - std::sqrt(w.R_U) * (u - p.u_ss)).norm(), 1e-12);
    const double cost = w.Q_R.dot(eR.cwiseAbs2()) + w.Q_omega.dot(ew.cwiseAbs2()) +
                        w.Q_T * std::pow(u.sum() - p.thrust_N, 2) +
                        w.R_U * (u - p.u_ss).squaredNorm();
    EXPECT_NEAR(ocp.stageCost(p, packAttitude(R, omega), u), cost, 1e-9 * cost);

    TerminalResidual rN;
    ocp.terminalResidual(p, packAttitude(R, omega), &rN);
    EXPECT_LT((rN.head<3>() - w.Q_R_terminal.cwiseSqrt().cwiseProduct(eR)).norm(), 1e-12);
    EXPECT_LT((rN.tail<3>() - w.Q_omega_terminal.cwiseSqrt().cwiseProduct(ew)).norm(), 1e-12);
  }
}

TEST_F(OcpTest, AttitudeErrorHasThePaperSignAndItsFalseMinimumAtPi) {
  // A small positive roll of R relative to R_d gives a positive x error...
  NodeParams p = ocp.hoverParams(15.0);
  const RotorVec u = p.u_ss;
  StageResidual r;
  ocp.stageResidual(p, packAttitude(so3::exp(Vec3(0.1, 0, 0)), Vec3::Zero()), u, &r);
  EXPECT_GT(r(0), 0.0);
  EXPECT_NEAR(r(0), std::sqrt(ocp.settings().weights.Q_R.x()) * std::sin(0.1), 1e-12);
  EXPECT_NEAR(r(1), 0.0, 1e-15);
  // ... and |e_R| = sin(angle) vanishes again upside down: the false minimum of the issue.
  ocp.stageResidual(p, packAttitude(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero()), u, &r);
  EXPECT_LT(r.head<3>().norm(), 1e-12);
}

TEST_F(OcpTest, StageJacobiansMatchFiniteDifferencesInTheEmbedding) {
  std::mt19937 rng(2);
  for (int t = 0; t < 20; ++t) {
    NodeParams p = randomParams(ocp, rng, t % 2 == 1);
    if (t % 4 == 0) p.input_weight_scale = 2.5;  // a governed node's heavier input weight
    // Off the manifold as well: the embedding Jacobian must hold for any 12 numbers.
    Vec12 x = packAttitude(randomRotation(rng), randomVec3(rng, 4.0));
    if (t % 3 == 0) x.head<9>() += 0.05 * Eigen::Matrix<double, 9, 1>::Random();
    const RotorVec u = randomThrusts(ocp, rng);
    StageResidual r;
    StageJx Jx;
    StageJu Ju;
    ocp.stageResidual(p, x, u, &r, &Jx, &Ju);
    const auto fx = [&](const Eigen::VectorXd& xv) {
      StageResidual rr;
      ocp.stageResidual(p, Vec12(xv), u, &rr);
      return Eigen::VectorXd(rr);
    };
    const auto fu = [&](const Eigen::VectorXd& uv) {
      StageResidual rr;
      ocp.stageResidual(p, x, RotorVec(uv), &rr);
      return Eigen::VectorXd(rr);
    };
    EXPECT_LT(scaledMaxError(Jx, so3nmpc::testing::jacobian(fx, x)), 1e-8);
    EXPECT_LT(scaledMaxError(Ju, so3nmpc::testing::jacobian(fu, Eigen::VectorXd(u))), 1e-8);
  }
}

// The input residual is sqrt(R_U) * input_weight_scale * (u - U_ss); nothing else moves.
TEST_F(OcpTest, InputWeightScaleScalesOnlyTheInputResidual) {
  std::mt19937 rng(5);
  NodeParams p = randomParams(ocp, rng, true);
  const Vec12 x = packAttitude(randomRotation(rng), randomVec3(rng, 2.0));
  const RotorVec u = randomThrusts(ocp, rng);
  StageResidual r1, r3;
  ocp.stageResidual(p, x, u, &r1);
  p.input_weight_scale = 3.0;
  ocp.stageResidual(p, x, u, &r3);
  const int nu = ocp.nu();
  EXPECT_TRUE(r3.head(r3.size() - nu).isApprox(r1.head(r1.size() - nu), 1e-15));
  EXPECT_TRUE(r3.tail(nu).isApprox(3.0 * r1.tail(nu), 1e-14));
  EXPECT_NEAR(r1.tail(nu).norm(), std::sqrt(OcpSettings{}.weights.R_U) * (u - p.u_ss).norm(),
              1e-12);
}

TEST_F(OcpTest, TerminalJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  for (int t = 0; t < 20; ++t) {
    const NodeParams p = randomParams(ocp, rng, t % 2 == 0);
    Vec12 x = packAttitude(randomRotation(rng), randomVec3(rng, 4.0));
    TerminalResidual r;
    TerminalJx Jx;
    ocp.terminalResidual(p, x, &r, &Jx);
    const auto f = [&](const Eigen::VectorXd& xv) {
      TerminalResidual rr;
      ocp.terminalResidual(p, Vec12(xv), &rr);
      return Eigen::VectorXd(rr);
    };
    EXPECT_LT(scaledMaxError(Jx, so3nmpc::testing::jacobian(f, x)), 1e-8);
  }
}

TEST_F(OcpTest, JacobiansAlongTheManifoldAgreeWithTheSO3Toolkit) {
  // Chained with the tangent basis, the embedding Jacobian must equal the right-perturbation
  // Jacobians of e_R and e_omega in lie/so3.hpp and central differences on SO(3).
  TangentStateSpace tangent;
  std::mt19937 rng(4);
  const Vec3 sQR = ocp.settings().weights.Q_R.cwiseSqrt();
  const Vec3 sQw = ocp.settings().weights.Q_omega.cwiseSqrt();
  for (int t = 0; t < 20; ++t) {
    const NodeParams p = randomParams(ocp, rng, false);
    const Mat3 R = randomRotation(rng);
    const Vec3 omega = randomVec3(rng, 4.0);
    const Vec12 x = packAttitude(R, omega);
    const RotorVec u = randomThrusts(ocp, rng);
    StageResidual r;
    StageJx Jx;
    ocp.stageResidual(p, x, u, &r, &Jx);
    IntegrateJacobian T;
    tangent.jacobianIntegrate(x, TangentVec::Zero(6), &T);
    const Eigen::MatrixXd Jt = Jx * T;  // 13 x 6
    EXPECT_LT((Jt.block(0, 0, 3, 3) - sQR.asDiagonal() * so3::attitudeErrorJacobian(R, p.R_d))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-12);
    EXPECT_LT(
        (Jt.block(3, 0, 3, 3) - sQw.asDiagonal() * so3::rateErrorJacobian(R, p.R_d, p.omega_d))
            .cwiseAbs()
            .maxCoeff(),
        1e-12);
    const auto g = [&](const Mat3& Rp) {
      StageResidual rr;
      ocp.stageResidual(p, packAttitude(Rp, omega), u, &rr);
      return Eigen::VectorXd(rr);
    };
    EXPECT_LT(scaledMaxError(Jt.leftCols(3), so3nmpc::testing::jacobianRight(g, R)), 1e-8);
  }
}

TEST_F(OcpTest, FreeHeadingDropsOnlyTheYawComponentOfTheAttitudeError) {
  std::mt19937 rng(5);
  NodeParams p = randomParams(ocp, rng, false);
  const Vec12 x = packAttitude(randomRotation(rng), randomVec3(rng, 2.0));
  const RotorVec u = randomThrusts(ocp, rng);
  StageResidual r0, r1;
  StageJx J0, J1;
  ocp.stageResidual(p, x, u, &r0, &J0);
  p.free_heading = true;
  ocp.stageResidual(p, x, u, &r1, &J1);
  EXPECT_NE(r0(2), 0.0);
  EXPECT_EQ(r1(2), 0.0);
  EXPECT_TRUE(J1.row(2).isZero());
  EXPECT_EQ(r0.head<2>(), r1.head<2>());
  EXPECT_EQ(r0.tail(10), r1.tail(10));
  TerminalResidual t1;
  ocp.terminalResidual(p, x, &t1);
  EXPECT_EQ(t1(2), 0.0);
}

TEST_F(OcpTest, ConstraintsAreRatesAndTheTerminalCone) {
  std::mt19937 rng(6);
  const double tilt = 0.7;
  const Mat3 R = so3::exp(Vec3(0.0, tilt, 0.0)) * so3::exp(Vec3(0, 0, 1.1));
  const Vec3 omega(1.0, -2.0, 3.0);
  const Vec12 x = packAttitude(R, omega);
  ConstraintVec g;
  ConstraintJx G;
  ocp.constraints(1, x, &g, &G);
  ASSERT_EQ(g.size(), 3);
  EXPECT_EQ(g, omega);
  ocp.constraints(ocp.N(), x, &g, &G);
  ASSERT_EQ(g.size(), 4);
  EXPECT_NEAR(g(3), std::cos(tilt), 1e-12);  // b3^T e3 = cos(tilt)
  const auto f = [&](const Eigen::VectorXd& xv) {
    ConstraintVec gg;
    ocp.constraints(ocp.N(), Vec12(xv), &gg);
    return Eigen::VectorXd(gg);
  };
  EXPECT_LT(scaledMaxError(G, so3nmpc::testing::jacobian(f, x)), 1e-9);
  ocp.constraints(0, x, &g, &G);
  EXPECT_EQ(g.size(), 0);

  ConstraintBounds b;
  NodeParams p = ocp.hoverParams(15.0);
  ocp.constraintBounds(ocp.N(), p, &b);
  const double wmax = 1000.0 * M_PI / 180.0;
  EXPECT_LT((b.lower.head<3>() - Vec3::Constant(-wmax)).norm(), 1e-12);
  EXPECT_LT((b.upper.head<3>() - Vec3::Constant(wmax)).norm(), 1e-12);
  EXPECT_NEAR(b.lower(3), std::cos(ocp.settings().cone_angle_rad), 1e-15);
  EXPECT_TRUE(std::isinf(b.upper(3)) && b.upper(3) > 0);
  EXPECT_TRUE((b.l1.array() > 0).all());
  // The cone bound is a node parameter, so a controller can relax it.
  p.cone_cos_min = -0.3;
  ocp.constraintBounds(ocp.N(), p, &b);
  EXPECT_EQ(b.lower(3), -0.3);
}

TEST_F(OcpTest, PenaltyChargesOnlyTheViolation) {
  const OcpSettings& s = ocp.settings();
  const double wmax = ocp.omegaMax().x();
  // Upside down with one rate 1 rad/s above its limit: both soft rows are violated.
  const Vec12 x = packAttitude(so3::exp(Vec3(M_PI, 0, 0)), Vec3(wmax + 1.0, 0.0, 0.0));
  const double cone_viol = std::cos(s.cone_angle_rad) + 1.0;
  const double expected = s.rate_penalty.l1 * 1.0 + 0.5 * s.rate_penalty.l2 * 1.0 +
                          s.cone_penalty.l1 * cone_viol +
                          0.5 * s.cone_penalty.l2 * cone_viol * cone_viol;
  const NodeParams p = ocp.hoverParams(15.0);
  EXPECT_NEAR(ocp.constraintPenalty(ocp.N(), p, x), expected, 1e-9 * expected);
  EXPECT_NEAR(ocp.constraintPenalty(1, p, x), s.rate_penalty.l1 + 0.5 * s.rate_penalty.l2,
              1e-9 * s.rate_penalty.l1);
  const Vec12 level = packAttitude(Mat3::Identity(), Vec3::Zero());
  EXPECT_EQ(ocp.constraintPenalty(ocp.N(), p, level), 0.0);
}

TEST_F(OcpTest, DynamicsUseOneIntervalOfTheHorizon) {
  std::mt19937 rng(7);
  const Vec12 x = packAttitude(randomRotation(rng), randomVec3(rng, 2.0));
  const RotorVec u = randomThrusts(ocp, rng);
  Vec12 a, b;
  Mat12 A;
  Mat12xU B;
  ASSERT_TRUE(ocp.dynamics(x, u, &a, &A, &B));
  ASSERT_TRUE(ocp.integrator().step(x, u, 0.05 / 10, &b));
  EXPECT_EQ(a, b);
  EXPECT_EQ(B.cols(), 6);
  RotorVec bad = u;
  bad(2) = std::nan("");
  EXPECT_FALSE(ocp.dynamics(x, bad, &a));
}

TEST_F(OcpTest, HoverParamsAndUsabilityChecks) {
  NodeParams p = ocp.hoverParams(15.0);
  EXPECT_NEAR(p.u_ss.sum(), 15.0, 1e-12);
  EXPECT_TRUE(ocp.isUsable(p));
  NodeParams q = p;
  q.R_d(0, 0) = std::nan("");
  EXPECT_FALSE(ocp.isUsable(q));
  q = p;
  q.R_d = 1.1 * Mat3::Identity();
  EXPECT_FALSE(ocp.isUsable(q));
  q = p;
  q.f_min(3) = q.f_max(3) + 1.0;
  EXPECT_FALSE(ocp.isUsable(q));
  q = p;
  q.u_ss = RotorVec::Zero(4);
  EXPECT_FALSE(ocp.isUsable(q));
  q = p;
  q.thrust_N = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(ocp.isUsable(q));
  q = p;
  q.cone_cos_min = 1.5;
  EXPECT_FALSE(ocp.isUsable(q));
  q = p;
  q.input_weight_scale = 0.0;
  EXPECT_FALSE(ocp.isUsable(q));
  q.input_weight_scale = std::nan("");
  EXPECT_FALSE(ocp.isUsable(q));
  EXPECT_NEAR(p.cone_cos_min, std::cos(ocp.settings().cone_angle_rad), 1e-15);
  // A failed rotor (upper bound 0) is a usable parameter set.
  q = p;
  q.f_max(1) = 0.0;
  EXPECT_TRUE(ocp.isUsable(q));
}

TEST_F(OcpTest, EvaluationsDoNotAllocate) {
  std::mt19937 rng(8);
  const NodeParams p = randomParams(ocp, rng, false);
  const Vec12 x = packAttitude(randomRotation(rng), randomVec3(rng, 2.0));
  const RotorVec u = randomThrusts(ocp, rng);
  StageResidual r;
  StageJx Jx;
  StageJu Ju;
  TerminalResidual rN;
  TerminalJx JN;
  ConstraintVec g;
  ConstraintJx G;
  ConstraintBounds b;
  Vec12 xn;
  Mat12 A;
  Mat12xU B;
  so3nmpc::testing::AllocationGuard guard;
  ocp.stageResidual(p, x, u, &r, &Jx, &Ju);
  ocp.terminalResidual(p, x, &rN, &JN);
  ocp.constraints(ocp.N(), x, &g, &G);
  ocp.constraintBounds(ocp.N(), p, &b);
  ocp.dynamics(x, u, &xn, &A, &B);
  const bool ok = ocp.isUsable(p);
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(ok);
}

TEST(OcpSettingsValidation, NamesTheBadField) {
  const auto message = [](const OcpSettings& s) {
    try {
      AttitudeOcp o(firefly(), s);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  OcpSettings s;
  s.num_intervals = 0;
  EXPECT_NE(message(s).find("num_intervals"), std::string::npos);
  s = OcpSettings{};
  s.horizon_s = -1.0;
  EXPECT_NE(message(s).find("horizon_s"), std::string::npos);
  s = OcpSettings{};
  s.weights.R_U = 0.0;
  EXPECT_NE(message(s).find("R_U"), std::string::npos);
  s = OcpSettings{};
  s.weights.Q_R.y() = -1.0;
  EXPECT_NE(message(s).find("Q_R"), std::string::npos);
  s = OcpSettings{};
  s.cone_angle_rad = 4.0;
  EXPECT_NE(message(s).find("cone_angle_rad"), std::string::npos);
  s = OcpSettings{};
  s.rate_penalty.l1 = 0.0;
  EXPECT_NE(message(s).find("rate_penalty.l1"), std::string::npos);
  s = OcpSettings{};
  s.integrator.substeps = 0;
  EXPECT_NE(message(s).find("substeps"), std::string::npos);
  EXPECT_EQ(validate(OcpSettings{}), "");
}

}  // namespace
