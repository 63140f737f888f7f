// A = dx+/dx and B = dx+/df against central finite differences on the 12 entries and the
// thrusts, for every integrator configuration, two airframes, |omega| up to 10 rad/s and
// h = 1 ms ... 5 ms.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>

#include "so3nmpc/integrator/attitude_integrator.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"

using namespace so3nmpc;

namespace {

struct Config {
  const char* name;
  IntegratorSettings settings;
};

const Config kConfigs[] = {
    {"cg3_rodrigues", {IntegratorType::kCrouchGrossman3, ExpMethod::kRodrigues, 1}},
    {"cg3_truncated", {IntegratorType::kCrouchGrossman3, ExpMethod::kTruncatedSeries, 1}},
    {"rk4", {IntegratorType::kRk4, ExpMethod::kRodrigues, 1}},
    {"cg3_rodrigues_3substeps", {IntegratorType::kCrouchGrossman3, ExpMethod::kRodrigues, 3}},
    {"rk4_2substeps", {IntegratorType::kRk4, ExpMethod::kRodrigues, 2}},
};

// A quadrotor with a full (non-diagonal) inertia, so a transposed J or J^-1 shows up.
VehicleParams skewQuadParams() {
  VehicleParams p = fireflyParams();
  p.name = "skew_quad";
  p.mass_kg = 1.0;
  p.inertia_kgm2 << 0.030, 0.002, -0.001, 0.002, 0.040, 0.003, -0.001, 0.003, 0.070;
  const double d = M_PI / 180.0;
  p.rotors = circularRotors(0.17, {45 * d, 135 * d, -135 * d, -45 * d},
                            {Spin::kCcw, Spin::kCw, Spin::kCcw, Spin::kCw});
  p.f_max_N = 7.0;
  return p;
}

struct Sample {
  Vec12 x;
  RotorVec f;
  double h;
};

Mat3 randomRotation(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vec3 a(u(rng), u(rng), u(rng));
  while (a.norm() > 1.0 || a.norm() < 1e-3) a = Vec3(u(rng), u(rng), u(rng));
  return so3::exp(M_PI * a);
}

std::vector<Sample> samples(const Vehicle& v) {
  std::mt19937 rng(20150526);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> thrust(v.params().f_min_N, v.params().f_max_N);
  std::vector<Sample> out;
  for (double h : {1e-3, 2.5e-3, 5e-3}) {
    for (double w_norm : {0.0, 1.0, 4.0, 10.0, 10.0}) {
      Vec3 w(u(rng), u(rng), u(rng));
      w = w_norm * w.normalized();
      RotorVec f(v.rotorCount());
      for (int i = 0; i < f.size(); ++i) f(i) = thrust(rng);
      out.push_back({packAttitude(randomRotation(rng), w), f, h});
    }
  }
  // The embedding: R need not be a rotation, and A is still the plain entry-wise Jacobian.
  Mat3 M = randomRotation(rng);
  M += 0.05 * Mat3::Random();
  out.push_back({packAttitude(M, Vec3(6.0, -8.0, 0.0)), v.fMax(), 5e-3});
  return out;
}

Vec12 next(const AttitudeIntegrator& I, const Vec12& x, const RotorVec& f, double h) {
  Vec12 y;
  EXPECT_TRUE(I.step(x, f, h, &y));
  return y;
}

double maxAbs(const Eigen::MatrixXd& M) { return M.cwiseAbs().maxCoeff(); }

class Sensitivities : public ::testing::TestWithParam<Config> {};

}  // namespace

TEST_P(Sensitivities, MatchCentralFiniteDifferences) {
  for (const VehicleParams& p : {fireflyParams(), skewQuadParams()}) {
    const Vehicle v(p);
    const AttitudeIntegrator I(v, GetParam().settings);
    const int n = v.rotorCount();
    for (const Sample& s : samples(v)) {
      Vec12 y;
      Mat12 A;
      Mat12xU B;
      ASSERT_TRUE(I.step(s.x, s.f, s.h, &y, &A, &B));
      ASSERT_EQ(B.cols(), n);
      EXPECT_LT((y - next(I, s.x, s.f, s.h)).norm(), 1e-15) << "sensitivities changed x+";

      Mat12 A_fd;
      for (int i = 0; i < 12; ++i) {
        const double e = 1e-6 * std::max(1.0, std::abs(s.x(i)));
        Vec12 xp = s.x, xm = s.x;
        xp(i) += e;
        xm(i) -= e;
        A_fd.col(i) = (next(I, xp, s.f, s.h) - next(I, xm, s.f, s.h)) / (2.0 * e);
      }
      Mat12xU B_fd(12, n);
      for (int i = 0; i < n; ++i) {
        const double e = 1e-4;
        RotorVec fp = s.f, fm = s.f;
        fp(i) += e;
        fm(i) -= e;
        B_fd.col(i) = (next(I, s.x, fp, s.h) - next(I, s.x, fm, s.h)) / (2.0 * e);
      }
      const std::string where = std::string(GetParam().name) + " " + p.name +
                                " h=" + std::to_string(s.h) +
                                " |w|=" + std::to_string(rateOf(s.x).norm());
      EXPECT_LT(maxAbs(A - A_fd), 1e-6 * std::max(1.0, maxAbs(A))) << where;
      EXPECT_LT(maxAbs(B - B_fd), 1e-6 * maxAbs(B)) << where;
      // Rotor thrust reaches R only through omega: a non-trivial R block must be present.
      EXPECT_GT(maxAbs(B.topRows<9>()), 0.0) << where;
    }
  }
}

TEST_P(Sensitivities, TangentPerturbationOfTheAttitude) {
  // What the OCP does with A: R <- R exp(eps d^) moves vec(R) along vec(R d^).
  const Vehicle v(fireflyParams());
  const AttitudeIntegrator I(v, GetParam().settings);
  const Mat3 R = so3::exp(Vec3(0.4, -1.2, 2.0));
  const Vec12 x = packAttitude(R, Vec3(7.0, 3.0, -6.0));
  const RotorVec f = RotorVec::LinSpaced(6, 1.0, 5.0);
  Vec12 y;
  Mat12 A;
  ASSERT_TRUE(I.step(x, f, 4e-3, &y, &A));
  const double eps = 1e-6;
  for (int k = 0; k < 3; ++k) {
    const Vec3 d = Vec3::Unit(k);
    Vec12 dx = Vec12::Zero();
    const Mat3 RD = R * so3::hat(d);
    dx.head<9>() = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(RD.data());
    const Vec12 fd = (next(I, packAttitude(R * so3::exp(eps * d), rateOf(x)), f, 4e-3) -
                      next(I, packAttitude(R * so3::exp(-eps * d), rateOf(x)), f, 4e-3)) /
                     (2.0 * eps);
    EXPECT_LT((A * dx - fd).cwiseAbs().maxCoeff(), 1e-8) << "k=" << k;
  }
}

TEST_P(Sensitivities, ThrustSignsFollowTheRotorGeometry) {
  // Firefly rotor 2 (index 1) sits on +b2, rotor 5 (index 4) on -b2: more thrust on the left
  // lifts the left side, a positive roll rate. At rest with balanced thrust the linearisation is
  // d omega+ = h J^-1 M_f df and dR+ = (h^2/2) (J^-1 M_f df)^, with no gyroscopic coupling.
  const Vehicle v(fireflyParams());
  const AttitudeIntegrator I(v, GetParam().settings);
  const double h = 2e-3;
  Vec12 y;
  Mat12 A;
  Mat12xU B;
  ASSERT_TRUE(I.step(packAttitude(Mat3::Identity(), Vec3::Zero()), v.fMax() * 0.4, h, &y, &A, &B));
  EXPECT_GT(B(9, 1), 0.0);
  EXPECT_LT(B(9, 4), 0.0);
  const Mat3xU expected = h * v.inertiaInverse() * v.momentAllocation();
  EXPECT_LT(maxAbs(B.bottomRows<3>() - expected), 1e-9);
  // Entry 5 is the z-component of b2, and (a^) e2 = (-a_z, 0, a_x).
  EXPECT_NEAR(B(5, 1), 0.5 * h * h * (v.inertiaInverse() * v.momentAllocation())(0, 1), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(AllIntegrators, Sensitivities, ::testing::ValuesIn(kConfigs),
                         [](const ::testing::TestParamInfo<Config>& i) { return i.param.name; });
