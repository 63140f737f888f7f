// Wrench allocation: exact where the wrench is reachable, bounded always, roll/pitch kept
// before thrust and yaw under saturation, the QP solution optimal, failed rotors honoured.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/LU>

#include "so3nmpc/control/wrench_allocation.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc {
namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

Vec4 hoverWrench(const Vehicle& v) { return Vec4(v.mass() * kGravity, 0, 0, 0); }

bool inBounds(const RotorVec& f, const WrenchAllocator& a) {
  return ((f - a.lowerBounds()).array() >= -1e-12).all() &&
         ((a.upperBounds() - f).array() >= -1e-12).all();
}

TEST(WrenchAllocation, ReachableWrenchesAreReproducedExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (AllocationMethod m : {AllocationMethod::kPrioritized, AllocationMethod::kPseudoInverseClip}) {
    WrenchAllocator alloc(firefly(), m);
    for (int k = 0; k < 500; ++k) {
      const Vec4 w = hoverWrench(firefly()) + Vec4(4.0 * u(rng), 0.6 * u(rng), 0.6 * u(rng), 0.1 * u(rng));
      const RotorVec f = alloc.allocate(w);
      ASSERT_TRUE(inBounds(f, alloc));
      EXPECT_LT((firefly().wrench(f) - w).cwiseAbs().maxCoeff(), 1e-12) << toString(m);
      EXPECT_FALSE(alloc.lastSaturated());
      EXPECT_EQ(alloc.lastIterations(), 0);
    }
  }
}

TEST(WrenchAllocation, HoverGivesEqualThrusts) {
  WrenchAllocator alloc(firefly());
  const RotorVec f = alloc.allocate(hoverWrench(firefly()));
  EXPECT_LT((f.array() - firefly().hoverThrustPerRotor()).abs().maxCoeff(), 1e-12);
}

/// The documented objective of the prioritised problem.
double objective(const Vehicle& v, const RotorVec& f, const Vec4& w, const AllocationWeights& aw) {
  const AllocationMatrix& A = v.allocation();
  const double fmax = v.params().f_max_N;
  const double wk[4] = {aw.thrust, aw.roll_pitch, aw.roll_pitch, aw.yaw};
  const Vec4 r = A * f - w;
  const RotorVec f_exact =
      A.transpose() * (Eigen::Matrix4d(A * A.transpose()).inverse() * w);
  double J = 0.0;
  for (int k = 0; k < 4; ++k) {
    double pos = 0.0, neg = 0.0;
    for (int i = 0; i < A.cols(); ++i) (A(k, i) > 0 ? pos : neg) += std::abs(A(k, i));
    const double s = fmax * std::max(pos, neg);
    J += wk[k] * (r(k) / s) * (r(k) / s);
  }
  return J + aw.regularization * ((f - f_exact) / fmax).squaredNorm();
}

TEST(WrenchAllocation, SaturatedSolutionIsTheBoxConstrainedOptimum) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  WrenchAllocator alloc(firefly());
  const AllocationWeights aw;
  int saturated = 0;
  for (int k = 0; k < 200; ++k) {
    const Vec4 w(15.0 + 20.0 * u(rng), 4.0 * u(rng), 4.0 * u(rng), 1.5 * u(rng));
    const RotorVec f = alloc.allocate(w);
    ASSERT_TRUE(inBounds(f, alloc));
    if (!alloc.lastSaturated()) continue;
    ++saturated;
    const double J = objective(firefly(), f, w, aw);
    // No feasible point nearby or far is better: random feasible perturbations and corners.
    for (int j = 0; j < 300; ++j) {
      RotorVec g = f;
      const double scale = j < 150 ? 1e-3 : 3.0;
      for (int i = 0; i < 6; ++i) g(i) = std::clamp(g(i) + scale * u(rng), 0.0, 6.13);
      EXPECT_GE(objective(firefly(), g, w, aw), J - 1e-12 * (1.0 + J));
    }
  }
  EXPECT_GT(saturated, 100);
}

TEST(WrenchAllocation, UnderSaturationRollPitchBeforeThrustBeforeYaw) {
  WrenchAllocator prio(firefly(), AllocationMethod::kPrioritized);
  WrenchAllocator clip(firefly(), AllocationMethod::kPseudoInverseClip);
  // Hover thrust with a strong roll demand and an impossible yaw demand.
  const Vec4 w(firefly().mass() * kGravity, 1.5, -0.8, 2.0);
  const RotorVec fp = prio.allocate(w), fc = clip.allocate(w);
  EXPECT_TRUE(prio.lastSaturated());
  const Vec4 rp = firefly().wrench(fp) - w, rc = firefly().wrench(fc) - w;
  const double roll_pitch_err_p = rp.segment<2>(1).norm() / w.segment<2>(1).norm();
  const double roll_pitch_err_c = rc.segment<2>(1).norm() / w.segment<2>(1).norm();
  const double yaw_err_p = std::abs(rp(3)) / std::abs(w(3));
  std::printf("prioritised: roll/pitch err %.2e, thrust err %.2e, yaw err %.3f; clipped: "
              "roll/pitch err %.3f\n",
              roll_pitch_err_p, std::abs(rp(0)) / w(0), yaw_err_p, roll_pitch_err_c);
  EXPECT_LT(roll_pitch_err_p, 1e-3);
  EXPECT_LT(std::abs(rp(0)) / w(0), 0.05);
  EXPECT_GT(yaw_err_p, 0.3);  // yaw is what gives
  EXPECT_LT(roll_pitch_err_p, 0.1 * roll_pitch_err_c);
  // The yaw that is delivered still has the right sign.
  EXPECT_GT(firefly().wrench(fp)(3), 0.0);
}

TEST(WrenchAllocation, RollPitchWinOverThrustWhenThrustIsTooHigh) {
  WrenchAllocator prio(firefly());
  const Vec4 w(6 * 6.13, 0.8, 0.0, 0.0);  // full thrust leaves no room for any roll moment
  const Vec4 r = firefly().wrench(prio.allocate(w)) - w;
  EXPECT_LT(std::abs(r(1)) / 0.8, 1e-2);
  EXPECT_LT(r(0), -0.5);  // thrust was reduced to make room
}

TEST(WrenchAllocation, FailedRotorStaysOffAndRollPitchThrustAreKept) {
  WrenchAllocator alloc(firefly());
  alloc.setRotorBounds(0, 0.0, 0.0);
  const Vec4 w = hoverWrench(firefly()) + Vec4(0.0, 0.1, -0.05, 0.0);
  const RotorVec f = alloc.allocate(w);
  EXPECT_DOUBLE_EQ(f(0), 0.0);
  ASSERT_TRUE(inBounds(f, alloc));
  const Vec4 r = firefly().wrench(f) - w;
  EXPECT_LT(r.head<3>().cwiseAbs().maxCoeff(), 1e-3);
  alloc.resetBounds();
  EXPECT_GT(alloc.allocate(w)(0), 1.0);
}

TEST(WrenchAllocation, BadInputIsBounded) {
  WrenchAllocator alloc(firefly());
  const RotorVec f = alloc.allocate(Vec4(std::nan(""), 0, 0, 0));
  EXPECT_TRUE(f.allFinite());
  EXPECT_TRUE(inBounds(f, alloc));
  const RotorVec g = alloc.allocate(Vec4(1e9, -1e9, 1e9, -1e9));
  EXPECT_TRUE(g.allFinite());
  EXPECT_TRUE(inBounds(g, alloc));
  EXPECT_THROW(alloc.setRotorBounds(6, 0, 0), std::invalid_argument);
  AllocationWeights bad;
  bad.yaw = -1.0;
  EXPECT_THROW(WrenchAllocator(firefly(), AllocationMethod::kPrioritized, bad),
               std::invalid_argument);
  EXPECT_EQ(allocationMethodFromString("pseudo_inverse_clip"), AllocationMethod::kPseudoInverseClip);
  EXPECT_THROW(allocationMethodFromString("magic"), std::invalid_argument);
}

TEST(WrenchAllocation, QuadAndOctoWork) {
  VehicleParams quad = fireflyParams();
  const double d = M_PI / 180.0;
  quad.rotors = circularRotors(0.2, {45 * d, 135 * d, -135 * d, -45 * d},
                               {Spin::kCcw, Spin::kCw, Spin::kCcw, Spin::kCw});
  VehicleParams octo = fireflyParams();
  std::vector<double> a;
  std::vector<Spin> s;
  for (int i = 0; i < 8; ++i) {
    a.push_back((22.5 + 45.0 * i) * d);
    s.push_back(i % 2 ? Spin::kCw : Spin::kCcw);
  }
  octo.rotors = circularRotors(0.25, a, s);
  for (const VehicleParams& p : {quad, octo}) {
    const Vehicle v(p);
    WrenchAllocator alloc(v);
    const Vec4 w = hoverWrench(v) + Vec4(1.0, 0.2, -0.1, 0.02);
    EXPECT_LT((v.wrench(alloc.allocate(w)) - w).cwiseAbs().maxCoeff(), 1e-12);
    // A roll moment reachable at hover thrust (the quad reaches 1.33 N m) with an impossible
    // yaw demand: roll is delivered, yaw gives.
    const Vec4 hard(v.mass() * kGravity, 1.0, 0.0, 3.0);
    const RotorVec f = alloc.allocate(hard);
    EXPECT_TRUE(inBounds(f, alloc));
    // Priorities are weights 1e4 : 1, so the roll kept is exact to a few 1e-3.
    EXPECT_LT(std::abs(v.wrench(f)(1) - 1.0), 5e-3) << p.rotorCount() << " rotors";
    EXPECT_LT(v.wrench(f)(3), 2.0) << p.rotorCount() << " rotors";
  }
}

TEST(WrenchAllocation, AllocateDoesNotTouchTheHeap) {
  WrenchAllocator alloc(firefly());
  alloc.allocate(Vec4(20, 3, 3, 2));
  testing::AllocationGuard guard;
  double sink = 0.0;
  for (int k = 0; k < 100; ++k) {
    sink += alloc.allocate(Vec4(15.0 + 0.1 * k, 3.0, -2.0, 1.5)).sum();
    sink += alloc.allocate(hoverWrench(firefly())).sum();
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GT(sink, 0.0);
}

}  // namespace
}  // namespace so3nmpc
