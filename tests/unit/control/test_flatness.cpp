// Differential flatness: omega_d must equal (R_d^T dR_d/dt)^vee of so3::desiredAttitude,
// differentiated numerically along smooth trajectories, on both construction branches.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>

#include "so3nmpc/control/flatness.hpp"
#include "so3nmpc/control/reference.hpp"
#include "so3nmpc/control/trajectories.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc {
namespace {

constexpr double kMass = 1.54;

/// Body rate of t -> R(t) by a central difference on the group: log(R^T R(t +- h)) / h.
Vec3 numericBodyRate(const std::function<Mat3(double)>& R, double t, double h = 1e-5) {
  const Mat3 R0 = R(t);
  return (so3::log(R0.transpose() * R(t + h)) - so3::log(R0.transpose() * R(t - h))) / (2.0 * h);
}

TEST(Flatness, SpiralMatchesFiniteDifferenceOfDesiredAttitude) {
  const SpiralReference spiral;
  auto Rd = [&](double t) {
    const FlatReference r = spiral.at(t);
    return so3::desiredAttitude(kMass * (r.a_W + kGravity * Vec3::UnitZ()), r.yaw_rad);
  };
  double worst = 0.0;
  for (double t = 0.0; t <= 20.0; t += 0.37) {
    const FlatReference r = spiral.at(t);
    const FlatAttitude fa =
        flatAttitudeFromAcceleration(kMass, r.a_W, r.j_W, r.yaw_rad, r.yaw_rate_rad_s);
    EXPECT_LT((fa.R_d - Rd(t)).cwiseAbs().maxCoeff(), 1e-15);
    const Vec3 w_fd = numericBodyRate(Rd, t);
    worst = std::max(worst, (fa.omega_d - w_fd).norm());
    EXPECT_LT((fa.omega_d - w_fd).norm(), 1e-7) << "t = " << t;
    // The spiral has real roll/pitch rates, not just yaw: the test would see a dropped term.
    EXPECT_GT(std::hypot(fa.omega_d.x(), fa.omega_d.y()), 0.1);
  }
  std::cout << "spiral: max |omega_d - finite difference| = " << worst << " rad/s\n";
}

TEST(Flatness, MatchesTheReferenceModuleDerivation) {
  // reference.hpp's desiredBodyRate differentiates each normalisation explicitly; this file's
  // closed form must agree with it everywhere off the degenerate branch.
  const SpiralReference spiral;
  for (double t = 0.0; t <= 20.0; t += 0.5) {
    const FlatReference r = spiral.at(t);
    const Vec3 T = kMass * (r.a_W + kGravity * Vec3::UnitZ());
    const FlatAttitude fa = flatAttitude(T, kMass * r.j_W, r.yaw_rad, r.yaw_rate_rad_s);
    const Vec3 w = desiredBodyRate(T, kMass * r.j_W, r.yaw_rad, r.yaw_rate_rad_s);
    EXPECT_LT((fa.omega_d - w).norm(), 1e-12) << "t = " << t;
  }
}

// A thrust vector that swings through large tilts, passes below the horizon (T_z < 0) and
// spins the heading: every term of the formula matters here.
Vec3 aggressiveThrust(double t) {
  return Vec3(9.0 * std::sin(1.3 * t), 7.0 * std::cos(2.1 * t + 0.4), 4.0 + 12.0 * std::sin(0.7 * t));
}
Vec3 aggressiveThrustRate(double t) {
  return Vec3(9.0 * 1.3 * std::cos(1.3 * t), -7.0 * 2.1 * std::sin(2.1 * t + 0.4),
              12.0 * 0.7 * std::cos(0.7 * t));
}
double aggressiveYaw(double t) { return 0.8 * t + 0.6 * std::sin(1.7 * t); }
double aggressiveYawRate(double t) { return 0.8 + 0.6 * 1.7 * std::cos(1.7 * t); }

TEST(Flatness, AggressiveTiltAndHeadingMatchFiniteDifference) {
  auto Rd = [](double t) { return so3::desiredAttitude(aggressiveThrust(t), aggressiveYaw(t)); };
  int inverted = 0;
  for (double t = 0.0; t <= 12.0; t += 0.071) {
    const FlatAttitude fa =
        flatAttitude(aggressiveThrust(t), aggressiveThrustRate(t), aggressiveYaw(t),
                     aggressiveYawRate(t));
    if (aggressiveThrust(t).z() < 0.0) ++inverted;
    const Vec3 w_fd = numericBodyRate(Rd, t);
    EXPECT_LT((fa.omega_d - w_fd).norm(), 2e-6 * std::max(1.0, w_fd.norm())) << "t = " << t;
  }
  EXPECT_GT(inverted, 10);  // the trajectory really went upside down
}

TEST(Flatness, DegenerateBranchMatchesFiniteDifference) {
  // T along the heading vector b1c at all times: desiredAttitude's b2c construction is used
  // throughout (b3 = b1c exactly, 90 deg pitch following the heading).
  auto psi = [](double t) { return 0.3 + 0.9 * std::sin(t); };
  auto psi_dot = [](double t) { return 0.9 * std::cos(t); };
  auto T = [&](double t) {
    return Vec3((8.0 + std::sin(2 * t)) * std::cos(psi(t)), (8.0 + std::sin(2 * t)) * std::sin(psi(t)),
                0.0);
  };
  auto T_dot = [&](double t) {
    const double s = 8.0 + std::sin(2 * t), sd = 2 * std::cos(2 * t);
    return Vec3(sd * std::cos(psi(t)) - s * std::sin(psi(t)) * psi_dot(t),
                sd * std::sin(psi(t)) + s * std::cos(psi(t)) * psi_dot(t), 0.0);
  };
  auto Rd = [&](double t) { return so3::desiredAttitude(T(t), psi(t)); };
  for (double t = 0.0; t <= 6.0; t += 0.29) {
    const FlatAttitude fa = flatAttitude(T(t), T_dot(t), psi(t), psi_dot(t));
    const Vec3 w_fd = numericBodyRate(Rd, t);
    EXPECT_LT((fa.omega_d - w_fd).norm(), 1e-6) << "t = " << t;
    EXPECT_GT(fa.omega_d.norm(), 1e-3) << "t = " << t;  // the branch has a real rate to get right
  }
}

TEST(Flatness, LevelAndFreeFallCases) {
  // Level hover: only the heading rate.
  const FlatAttitude hover = flatAttitude(Vec3(0, 0, kMass * kGravity), Vec3::Zero(), 1.2, 0.7);
  EXPECT_LT((hover.omega_d - Vec3(0, 0, 0.7)).norm(), 1e-14);
  EXPECT_LT((hover.R_d - so3::exp(Vec3(0, 0, 1.2))).norm(), 1e-14);
  // Below min thrust R_d is level at the heading, whatever T_dot says.
  const FlatAttitude ff = flatAttitude(Vec3(0, 0, 1e-9), Vec3(50, -20, 3), -2.0, -0.4);
  EXPECT_LT((ff.omega_d - Vec3(0, 0, -0.4)).norm(), 1e-14);
  EXPECT_TRUE(so3::isRotation(ff.R_d));
  // Climbing straight up with heading rate: b3 stays e3, omega = psi_dot e3.
  const FlatAttitude up = flatAttitude(Vec3(0, 0, 20), Vec3(0, 0, 100), 0.0, 1.0);
  EXPECT_LT((up.omega_d - Vec3(0, 0, 1.0)).norm(), 1e-14);
}

TEST(Flatness, SignOfTiltRate) {
  // Thrust tilting toward +x at heading 0 is a positive pitch rate (about +b2), and toward +y a
  // negative roll rate (about -b1).
  const Vec3 T(0, 0, 15);
  EXPECT_GT(flatAttitude(T, Vec3(3, 0, 0), 0.0, 0.0).omega_d.y(), 0.0);
  EXPECT_LT(flatAttitude(T, Vec3(0, 3, 0), 0.0, 0.0).omega_d.x(), 0.0);
  EXPECT_NEAR(flatAttitude(T, Vec3(3, 0, 0), 0.0, 0.0).omega_d.y(), 3.0 / 15.0, 1e-14);
}

TEST(Flatness, NonFiniteInputGivesFiniteOutput) {
  const double nan = std::nan("");
  for (const FlatAttitude& fa :
       {flatAttitude(Vec3(nan, 0, 10), Vec3::Zero(), 0.0, 0.0),
        flatAttitude(Vec3(0, 0, 10), Vec3(nan, 0, 0), 0.0, 0.0),
        flatAttitude(Vec3(0, 0, 10), Vec3::Zero(), nan, 0.0),
        flatAttitude(Vec3(0, 0, 10), Vec3::Zero(), 0.0, nan)}) {
    EXPECT_TRUE(fa.omega_d.allFinite());
    EXPECT_TRUE(so3::isRotation(fa.R_d));
  }
}

TEST(Flatness, AllocationFree) {
  Vec3 sink = Vec3::Zero();
  testing::AllocationGuard guard;
  for (int i = 0; i < 100; ++i)
    sink += flatAttitude(aggressiveThrust(0.1 * i), aggressiveThrustRate(0.1 * i), 0.1 * i, 0.3)
                .omega_d;
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(sink.allFinite());
}

}  // namespace
}  // namespace so3nmpc
