// Reference sources and the flatness rate: desiredBodyRate is the body rate of
// desiredAttitude along any smooth path (checked on the group by finite differences), on
// both of its branches and below the thrust threshold.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "so3nmpc/control/reference.hpp"
#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {
namespace {

/// omega with R(t)^T R_dot(t) = omega^, by central differences on the group.
Vec3 numericRate(const std::function<Mat3(double)>& R, double t, double h = 1e-6) {
  const Mat3 R0 = R(t);
  return (so3::log(R0.transpose() * R(t + h)) - so3::log(R0.transpose() * R(t - h))) / (2 * h);
}

TEST(DesiredBodyRate, MatchesFiniteDifferencesOnTheRegularBranch) {
  auto T = [](double t) -> Vec3 { return Vec3(3 * std::sin(t), -2 * std::cos(1.7 * t), 15 + 4 * std::sin(0.5 * t)); };
  auto T_dot = [](double t) -> Vec3 { return Vec3(3 * std::cos(t), 3.4 * std::sin(1.7 * t), 2 * std::cos(0.5 * t)); };
  auto psi = [](double t) { return 0.4 * t - 0.2 * std::cos(2 * t); };
  auto psi_dot = [](double t) { return 0.4 + 0.4 * std::sin(2 * t); };
  auto R = [&](double t) { return so3::desiredAttitude(T(t), psi(t)); };
  for (double t = 0.0; t < 8.0; t += 0.23) {
    const Vec3 w = desiredBodyRate(T(t), T_dot(t), psi(t), psi_dot(t));
    const Vec3 w_fd = numericRate(R, t);
    EXPECT_LT((w - w_fd).norm(), 1e-7) << "t = " << t;
    EXPECT_GT(w.head<2>().norm(), 1e-3);  // tilting, not only yawing
  }
}

TEST(DesiredBodyRate, MatchesFiniteDifferencesOnTheDegenerateBranch) {
  // b3 along the heading vector: desiredAttitude keeps the side axis b2c instead.
  auto psi = [](double t) { return 0.5 * std::sin(t); };
  auto psi_dot = [](double t) { return 0.5 * std::cos(t); };
  auto T = [&](double t) -> Vec3 { return (6.0 + t) * Vec3(std::cos(psi(t)), std::sin(psi(t)), 0.0); };
  auto T_dot = [&](double t) -> Vec3 {
    return Vec3(std::cos(psi(t)), std::sin(psi(t)), 0.0) +
           (6.0 + t) * psi_dot(t) * Vec3(-std::sin(psi(t)), std::cos(psi(t)), 0.0);
  };
  auto R = [&](double t) { return so3::desiredAttitude(T(t), psi(t)); };
  for (double t = 0.0; t < 5.0; t += 0.31) {
    const Vec3 w = desiredBodyRate(T(t), T_dot(t), psi(t), psi_dot(t));
    EXPECT_LT((w - numericRate(R, t)).norm(), 1e-6) << "t = " << t;
  }
}

TEST(DesiredBodyRate, LevelZeroThrustAndBadInput) {
  // Level: only the heading rate.
  EXPECT_LT((desiredBodyRate(Vec3(0, 0, 15), Vec3::Zero(), 0.3, 0.7) - Vec3(0, 0, 0.7)).norm(), 1e-14);
  // A pure sideways thrust rate tilts about body x/y with the right sign: T_dot along +x at
  // level hover tips b3 towards +x, a positive pitch rate.
  const Vec3 w = desiredBodyRate(Vec3(0, 0, 15), Vec3(15, 0, 0), 0.0, 0.0);
  EXPECT_NEAR(w.y(), 1.0, 1e-12);
  EXPECT_NEAR(w.x(), 0.0, 1e-12);
  // Below the threshold R_d is level at the heading.
  EXPECT_LT((desiredBodyRate(Vec3::Zero(), Vec3(5, 0, 0), 1.0, -0.4) - Vec3(0, 0, -0.4)).norm(), 1e-15);
  const Vec3 bad = desiredBodyRate(Vec3(0, 0, 15), Vec3(std::nan(""), 0, 0), 0.0, 0.0);
  EXPECT_TRUE(bad.isZero(0.0));
}

TEST(ReferenceSources, ConstantAndStep) {
  const StateEstimate x;
  const Vec3 a(0, 0, 1), b(1, 0, 1), c3(1, 2, 3);
  ConstantReference c(hoverReference(c3, 0.5));
  const FlatReference c0 = c.sample(0.0, x), c1 = c.sample(100.0, x);
  EXPECT_TRUE(c0.p_W == c3);
  EXPECT_EQ(c1.yaw_rad, 0.5);
  StepReference s(hoverReference(a), hoverReference(b), 1.0);
  const FlatReference before = s.sample(0.999, x), on = s.sample(1.0, x), after = s.sample(5.0, x);
  EXPECT_TRUE(before.p_W == a);
  EXPECT_TRUE(on.p_W == b);
  EXPECT_TRUE(after.p_W == b);
  EXPECT_TRUE(after.v_W.isZero(0.0));
  s.reset();
  const FlatReference again = s.sample(0.5, x);
  EXPECT_TRUE(again.p_W == a);
}

}  // namespace
}  // namespace so3nmpc
