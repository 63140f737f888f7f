// The allocation matrix built from rotor geometry: one battery over every airframe, the
// Firefly's matrix entry by entry (docs/allocation.md), and proof that the entry checks catch a
// swapped rotor or a flipped spin.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "so3nmpc/model/vehicle.hpp"
#include "testing/alloc_counter.hpp"

namespace {

using namespace so3nmpc;

constexpr double kDeg = M_PI / 180.0;

VehicleParams quadXParams() {
  // PX4 Iris numbering and spins: 0 front-right CCW, 1 rear-left CCW, 2 front-left CW,
  // 3 rear-right CW (the front arms are longer: y = +-0.22 m ahead, +-0.20 m behind).
  VehicleParams p;
  p.name = "quad_x";
  p.mass_kg = 1.535;
  p.inertia_kgm2 = Vec3(0.029125, 0.029125, 0.055225).asDiagonal();
  const std::vector<std::pair<Vec3, Spin>> r = {{Vec3(0.13, -0.22, 0), Spin::kCcw},
                                                {Vec3(-0.13, 0.20, 0), Spin::kCcw},
                                                {Vec3(0.13, 0.22, 0), Spin::kCw},
                                                {Vec3(-0.13, -0.20, 0), Spin::kCw}};
  for (const auto& [pos, spin] : r) p.rotors.push_back(RotorParams{pos, spin});
  p.thrust_constant = 5.84e-6;
  p.moment_constant_m = 0.06;
  p.f_max_N = 5.84e-6 * 1100.0 * 1100.0;
  p.omega_max_rad_s = Vec3::Constant(2000.0 * kDeg);
  p.motor_tau_up_s = 0.0125;
  p.motor_tau_down_s = 0.025;
  return p;
}

VehicleParams octoXParams() {
  VehicleParams p;
  p.name = "octo_x";
  p.mass_kg = 2.6;
  p.inertia_kgm2 = Vec3(0.065, 0.065, 0.12).asDiagonal();
  std::vector<double> angles;
  std::vector<Spin> spins;
  for (int i = 0; i < 8; ++i) {
    angles.push_back((22.5 + 45.0 * i) * kDeg);
    spins.push_back(i % 2 == 0 ? Spin::kCcw : Spin::kCw);
  }
  p.rotors = circularRotors(0.33, angles, spins);
  p.thrust_constant = 8.54858e-6;
  p.moment_constant_m = 0.016;
  p.f_max_N = 6.0;
  p.omega_max_rad_s = Vec3::Constant(1000.0 * kDeg);
  return p;
}

int rank(const AllocationMatrix& A) {
  // Row-scale first: the yaw row (k_m ~ 0.02) would otherwise look small next to the thrust row.
  Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors> S = A;
  for (int r = 0; r < 4; ++r) S.row(r) /= S.row(r).cwiseAbs().maxCoeff();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(S);
  const auto sv = svd.singularValues();
  int k = 0;
  for (int i = 0; i < sv.size(); ++i) k += sv(i) > 1e-9 * sv(0) ? 1 : 0;
  return k;
}

// ----------------------------------------------------------------- the battery over airframes

struct Airframe {
  std::string name;
  VehicleParams (*make)();
};

class AllocationBattery : public ::testing::TestWithParam<Airframe> {};

TEST_P(AllocationBattery, EveryColumnIsTheRotorsThrustMomentAndDragTorque) {
  const VehicleParams p = GetParam().make();
  const Vehicle v(p);
  const AllocationMatrix& A = v.allocation();
  ASSERT_EQ(A.cols(), p.rotorCount());
  for (int i = 0; i < p.rotorCount(); ++i) {
    const RotorParams& r = p.rotors[static_cast<std::size_t>(i)];
    // r x (f e3) = f (y, -x, 0); a CCW rotor's drag torque on the body is -k_m f about b3.
    EXPECT_EQ(A(0, i), 1.0) << "rotor " << i;
    EXPECT_EQ(A(1, i), r.position_B.y()) << "rotor " << i;
    EXPECT_EQ(A(2, i), -r.position_B.x()) << "rotor " << i;
    EXPECT_EQ(A(3, i), r.spin == Spin::kCcw ? -p.moment_constant_m : p.moment_constant_m)
        << "rotor " << i;
    const Vec3 moment = r.position_B.cross(Vec3::UnitZ());
    EXPECT_LT((A.col(i).segment<2>(1) - moment.head<2>()).norm(), 1e-16);
  }
}

TEST_P(AllocationBattery, HasFullRankFour) {
  EXPECT_EQ(rank(Vehicle(GetParam().make()).allocation()), 4);
}

TEST_P(AllocationBattery, EqualThrustsGiveZeroMomentAndNTimesTheThrust) {
  const Vehicle v(GetParam().make());
  const int n = v.rotorCount();
  const double f = v.hoverThrustPerRotor();
  const Vec4 w = v.wrench(RotorVec::Constant(n, f));
  EXPECT_NEAR(w(0), n * f, 1e-12);
  EXPECT_NEAR(w(0), v.mass() * kGravity, 1e-12);
  EXPECT_LT(w.tail<3>().norm(), 1e-14);
}

TEST_P(AllocationBattery, WrenchIsAllocationTimesThrusts) {
  const Vehicle v(GetParam().make());
  RotorVec f(v.rotorCount());
  for (int i = 0; i < f.size(); ++i) f(i) = 0.5 + 0.37 * i;
  const Vec4 expected = v.allocation() * f;
  EXPECT_LT((v.wrench(f) - expected).norm(), 1e-15);
  EXPECT_LT((v.momentAllocation() * f - expected.tail<3>()).norm(), 1e-15);
}

TEST_P(AllocationBattery, OppositeRotorIsTheMirrorImageAndAnInvolution) {
  const VehicleParams p = GetParam().make();
  const Vehicle v(p);
  for (int i = 0; i < v.rotorCount(); ++i) {
    const int j = v.oppositeRotor(i);
    ASSERT_NE(j, i);
    EXPECT_EQ(v.oppositeRotor(j), i);
    const Vec3 ri = p.rotors[static_cast<std::size_t>(i)].position_B;
    const Vec3 rj = p.rotors[static_cast<std::size_t>(j)].position_B;
    EXPECT_LT((ri + rj).norm(), 0.03) << "rotor " << i << " vs " << j;
  }
}

TEST_P(AllocationBattery, WrenchAndBoundsDoNotAllocate) {
  const Vehicle v(GetParam().make());
  const RotorVec f = RotorVec::Constant(v.rotorCount(), 1.0);
  so3nmpc::testing::AllocationGuard guard;
  const Vec4 w = v.wrench(f);
  const RotorVec lo = v.fMin(), hi = v.fMax();
  const Mat3xU M = v.momentAllocation();
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GT(w(0) + lo.sum() + hi.sum() + M.sum(), 0.0);  // keep the results alive
}

INSTANTIATE_TEST_SUITE_P(Airframes, AllocationBattery,
                         ::testing::Values(Airframe{"firefly_hexa", &fireflyParams},
                                           Airframe{"quad_x", &quadXParams},
                                           Airframe{"octo_x", &octoXParams}),
                         [](const ::testing::TestParamInfo<Airframe>& i) { return i.param.name; });

// ----------------------------------------------------------------- the Firefly, entry by entry

// The Firefly's matrix derived by hand in docs/allocation.md: l = 0.215 m, k = 0.0365 m,
// rotors at 30, 90, 150, -150, -90, -30 deg spinning CCW, CW, CCW, CW, CCW, CW.
::testing::AssertionResult isFireflyAllocation(const AllocationMatrix& A) {
  const double l = 0.215, k = 0.0365;
  const double s30 = 0.5, c30 = std::sqrt(3.0) / 2.0;
  Eigen::Matrix<double, 4, 6> E;
  E << 1, 1, 1, 1, 1, 1,                                    // thrust
      l * s30, l, l * s30, -l * s30, -l, -l * s30,          // roll:  y_i
      -l * c30, 0, l * c30, l * c30, 0, -l * c30,           // pitch: -x_i
      -k, k, -k, k, -k, k;                                  // yaw:   -spin_i k
  if (A.rows() != 4 || A.cols() != 6) return ::testing::AssertionFailure() << "not 4 x 6";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 6; ++c)
      if (std::abs(A(r, c) - E(r, c)) > 1e-15)
        return ::testing::AssertionFailure()
               << "entry (" << r << ", " << c << ") is " << A(r, c) << ", expected " << E(r, c);
  return ::testing::AssertionSuccess();
}

TEST(FireflyAllocation, MatchesTheHandDerivedMatrix) {
  EXPECT_TRUE(isFireflyAllocation(Vehicle(fireflyParams()).allocation()));
}

TEST(FireflyAllocation, OppositeRotorsHaveNegatedMomentArmsAndOppositeYaw) {
  const Vehicle v(fireflyParams());
  const AllocationMatrix& A = v.allocation();
  for (int i = 0; i < 6; ++i) {
    const int j = (i + 3) % 6;
    EXPECT_EQ(v.oppositeRotor(i), j);
    EXPECT_NEAR(A(1, j), -A(1, i), 1e-16) << "roll, rotor " << i;
    EXPECT_NEAR(A(2, j), -A(2, i), 1e-16) << "pitch, rotor " << i;
    EXPECT_EQ(A(3, j), -A(3, i)) << "yaw, rotor " << i;  // hexa: opposite rotors counter-rotate
  }
}

TEST(FireflyAllocation, SignsOfSingleRotorMoments) {
  // Rotor 0 (front-left, CCW) pushing harder rolls right-side-down (+Mx), pitches nose-down
  // (-My: it is ahead of the CoM) and yaws the body clockwise (-Mz).
  const Vehicle v(fireflyParams());
  const Vec4 w = v.wrench((RotorVec(6) << 1, 0, 0, 0, 0, 0).finished());
  EXPECT_GT(w(1), 0.0);
  EXPECT_LT(w(2), 0.0);
  EXPECT_LT(w(3), 0.0);
  // Rotor 1 on the +b2 arm: pure roll, no pitch, CW so +Mz.
  const Vec4 w1 = v.wrench((RotorVec(6) << 0, 1, 0, 0, 0, 0).finished());
  EXPECT_NEAR(w1(1), 0.215, 1e-16);
  EXPECT_NEAR(w1(2), 0.0, 1e-16);
  EXPECT_GT(w1(3), 0.0);
}

TEST(FireflyAllocation, EntryCheckCatchesASwappedRotor) {
  for (const auto& [a, b] : std::vector<std::pair<int, int>>{{0, 1}, {0, 5}, {2, 3}, {1, 4}}) {
    VehicleParams p = fireflyParams();
    std::swap(p.rotors[static_cast<std::size_t>(a)].position_B,
              p.rotors[static_cast<std::size_t>(b)].position_B);
    const Vehicle v(p);
    EXPECT_EQ(rank(v.allocation()), 4);  // still a flyable matrix: only the entries tell
    EXPECT_FALSE(isFireflyAllocation(v.allocation())) << "swap " << a << ", " << b;
  }
}

TEST(FireflyAllocation, EntryCheckCatchesAFlippedSpin) {
  for (int i = 0; i < 6; ++i) {
    VehicleParams p = fireflyParams();
    Spin& s = p.rotors[static_cast<std::size_t>(i)].spin;
    s = s == Spin::kCcw ? Spin::kCw : Spin::kCcw;
    const Vehicle v(p);
    EXPECT_FALSE(isFireflyAllocation(v.allocation())) << "rotor " << i;
    // The symptom in flight: equal thrusts now produce a net yaw moment of 2 k f.
    const Vec4 w = v.wrench(RotorVec::Constant(6, 2.0));
    EXPECT_NEAR(std::abs(w(3)), 2.0 * 0.0365 * 2.0, 1e-15);
  }
}

// ----------------------------------------------------------------- opposite-rotor maps

TEST(OppositeRotor, HexaQuadAndOctoMaps) {
  const Vehicle hexa(fireflyParams());
  for (int i = 0; i < 6; ++i) EXPECT_EQ(hexa.oppositeRotor(i), (i + 3) % 6);
  const Vehicle quad(quadXParams());  // PX4 numbering: front-right <-> rear-left, etc.
  const std::vector<int> quad_map = {1, 0, 3, 2};
  for (int i = 0; i < 4; ++i) EXPECT_EQ(quad.oppositeRotor(i), quad_map[static_cast<std::size_t>(i)]);
  const Vehicle octo(octoXParams());
  for (int i = 0; i < 8; ++i) EXPECT_EQ(octo.oppositeRotor(i), (i + 4) % 8);
}

TEST(OppositeRotor, OctoXOppositeRotorsCoRotate) {
  // Unlike the hexacopter, i and i + 4 have the same parity: same spin, same yaw sign.
  const Vehicle octo(octoXParams());
  for (int i = 0; i < 8; ++i) EXPECT_EQ(octo.allocation()(3, i), octo.allocation()(3, (i + 4) % 8));
}

}  // namespace
