#include "so3nmpc/control/return_shaper.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace so3nmpc {
namespace {

using Vec2 = Eigen::Vector2d;

struct Flight {
  double arrived_s = std::numeric_limits<double>::infinity();  ///< |d| < 5 cm, |u| < 5 cm/s
  /// |d| < 1 m, |u| < 0.5 m/s: what the attitude sweep counts as home.
  double near_s = std::numeric_limits<double>::infinity();
  double max_speed = 0.0, max_accel = 0.0, max_jerk = 0.0;
  double max_dist = 0.0;
  double overshoot = 0.0;  ///< furthest past the goal along the start direction [m]
};

Flight fly(const ReturnShaperSettings& s, const Vec2& d0, const Vec2& u0, const Vec2& w0,
           double duration = 15.0) {
  ReturnShaper r(s);
  r.seed(d0, u0, w0);
  Flight f;
  const Vec2 along = d0.normalized();
  const double dt = 0.005;
  for (int k = 1; k * dt <= duration; ++k) {
    r.step(dt);
    f.max_speed = std::max(f.max_speed, r.velocity().norm());
    f.max_accel = std::max(f.max_accel, r.acceleration().norm());
    f.max_jerk = std::max(f.max_jerk, r.jerk().norm());
    f.max_dist = std::max(f.max_dist, r.offset().norm());
    f.overshoot = std::max(f.overshoot, -r.offset().dot(along));
    if (!std::isfinite(f.arrived_s) && r.offset().norm() < 0.05 && r.velocity().norm() < 0.05)
      f.arrived_s = k * dt;
    if (!std::isfinite(f.near_s) && r.offset().norm() < 1.0 && r.velocity().norm() < 0.5)
      f.near_s = k * dt;
  }
  return f;
}

// From 20 m at rest: at cruise speed, within the acceleration and jerk bounds, home without
// an overshoot of note.
TEST(ReturnShaper, FromFarAtRestItCruisesHomeWithinItsBounds) {
  const ReturnShaperSettings s;
  const Flight f = fly(s, Vec2(20.0, 0.0), Vec2::Zero(), Vec2::Zero());
  EXPECT_LT(f.arrived_s, 10.0);
  EXPECT_NEAR(f.max_speed, s.cruise_speed_m_s, 0.05);
  EXPECT_LE(f.max_accel, s.accel_m_s2 + 1e-9);
  EXPECT_LE(f.max_jerk, s.jerk_m_s3 + 1e-9);
  EXPECT_LT(f.overshoot, 0.1);
}

// Thrown outward at 1.5 m/s: below the excess speed it brakes at the cruise acceleration and
// jerk, turns around and comes home.
TEST(ReturnShaper, ASlowOutwardSpeedIsBrakedAtTheCruiseAcceleration) {
  const ReturnShaperSettings s;
  const Flight f = fly(s, Vec2(-0.6, 0.0), Vec2(-1.5, 0.0), Vec2::Zero());
  EXPECT_LT(f.arrived_s, 10.0);
  EXPECT_LE(f.max_accel, s.accel_m_s2 + 1e-9);
  EXPECT_LE(f.max_jerk, s.jerk_m_s3 + 1e-9);
  EXPECT_LT(f.overshoot, 0.1);
}

// Thrown at 10 m/s across and away: the braking acceleration is used, and it is home within
// 12 s; with braking no stronger than cruising it slides much further.
TEST(ReturnShaper, AFastVehicleBrakesHarder) {
  const ReturnShaperSettings s;
  const Flight f = fly(s, Vec2(8.0, 3.0), Vec2(5.0, -8.0), Vec2::Zero());
  EXPECT_GT(f.max_accel, 2.0 * s.accel_m_s2);
  EXPECT_LE(f.max_accel, s.braking_accel_m_s2 + 1e-9);
  // The jerk bound grows with the acceleration bound, no further.
  EXPECT_GT(f.max_jerk, s.jerk_m_s3 + 0.1);
  EXPECT_LE(f.max_jerk, s.jerk_m_s3 * s.braking_accel_m_s2 / s.accel_m_s2 + 1e-9);
  EXPECT_LT(f.arrived_s, 12.0);
  ReturnShaperSettings weak = s;
  weak.braking_accel_m_s2 = s.accel_m_s2;
  const Flight g = fly(weak, Vec2(8.0, 3.0), Vec2(5.0, -8.0), Vec2::Zero());
  EXPECT_GT(g.max_dist, f.max_dist + 10.0);
}

// Between the excess speed and twice it (the flip's 2.6 m/s sideways) the braking acceleration
// is raised part of the way: more than cruising, less than the full braking.
TEST(ReturnShaper, AMiddlingSpeedBrakesPartOfTheWay) {
  const ReturnShaperSettings s;
  const Flight f = fly(s, Vec2(-1.0, 0.0), Vec2(-2.6, 0.0), Vec2::Zero());
  EXPECT_GT(f.max_accel, s.accel_m_s2 + 0.5);
  EXPECT_LT(f.max_accel, s.braking_accel_m_s2 - 0.5);
  EXPECT_LT(f.arrived_s, 12.0);
  EXPECT_LT(f.overshoot, 0.1);
}

// A non-finite seed leaves the shaper at the goal, at rest.
TEST(ReturnShaper, ANonFiniteSeedIsTheGoal) {
  ReturnShaper r;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.seed(Vec2(nan, 1.0), Vec2::Zero(), Vec2::Zero());
  r.step(0.005);
  EXPECT_TRUE(r.offset().allFinite());
  EXPECT_LT(r.offset().norm(), 1e-12);
  r.seed(Vec2(1.0, 0.0), Vec2::Zero(), Vec2(std::numeric_limits<double>::infinity(), 0.0));
  EXPECT_EQ(r.acceleration(), Vec2::Zero());
}

// The seed keeps position and velocity and cuts the acceleration to what applies; a step of
// zero or non-finite length changes nothing.
TEST(ReturnShaper, SeedAndDegenerateSteps) {
  const ReturnShaperSettings s;
  ReturnShaper r(s);
  r.seed(Vec2(3.0, -4.0), Vec2(0.5, 0.5), Vec2(30.0, 0.0));
  EXPECT_EQ(r.offset(), Vec2(3.0, -4.0));
  EXPECT_EQ(r.velocity(), Vec2(0.5, 0.5));
  EXPECT_NEAR(r.acceleration().norm(), s.accel_m_s2, 1e-12);
  r.step(0.0);
  r.step(-1.0);
  r.step(std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(r.offset(), Vec2(3.0, -4.0));
  // At the goal at rest it stays there.
  r.seed(Vec2::Zero(), Vec2::Zero(), Vec2::Zero());
  for (int k = 0; k < 100; ++k) r.step(0.005);
  EXPECT_LT(r.offset().norm(), 1e-12);
}

// The far blend: 0 up to start_m, 1 from full_m, linear between; its integral is the integral
// of that weight (checked against the trapezoidal rule).
TEST(FarBlend, WeightAndItsIntegral) {
  FarBlend off;
  EXPECT_FALSE(off.on());
  EXPECT_EQ(off.weight(100.0), 0.0);
  EXPECT_EQ(off.integral(100.0), 0.0);
  FarBlend b;
  b.start_m = 4.0;
  b.full_m = 10.0;
  EXPECT_EQ(b.weight(3.0), 0.0);
  EXPECT_NEAR(b.weight(7.0), 0.5, 1e-12);
  EXPECT_EQ(b.weight(25.0), 1.0);
  double sum = 0.0;
  const double h = 1e-3;
  for (double d = 0.0; d < 20.0 - 1e-9; d += h) {
    sum += 0.5 * h * (b.weight(d) + b.weight(d + h));
    if (std::abs(d + h - std::round(d + h)) < 1e-9) {
      EXPECT_NEAR(b.integral(d + h), sum, 1e-6) << "d = " << d + h;
    }
  }
  EXPECT_TRUE(validate(b, "x.").empty());
  b.full_m = 4.0;
  EXPECT_NE(validate(b, "x.").find("x.full_m"), std::string::npos);
  b.start_m = -1.0;
  EXPECT_NE(validate(b, "x.").find("x.start_m"), std::string::npos);
}

// Far out the way back cruises faster and accelerates harder, and still brakes in: from 25 m at
// rest it is within 1 m (slower than 0.5 m/s, the sweep's home) 2 s sooner than without the
// blend (measured 7.1 s against 9.9 s), within the far bounds, without an overshoot of note, and
// settles (5 cm) within 15 s; inside start_m it flies as without it.
TEST(ReturnShaper, FarOutItFliesTheFarBoundsAndStillBrakesIn) {
  ReturnShaperSettings near_only;
  ReturnShaperSettings s;
  s.far.start_m = 5.0;
  s.far.full_m = 10.0;
  s.far_cruise_speed_m_s = 8.0;
  s.far_accel_m_s2 = 3.4;
  const Flight slow = fly(near_only, Vec2(25.0, 0.0), Vec2::Zero(), Vec2::Zero());
  const Flight fast = fly(s, Vec2(25.0, 0.0), Vec2::Zero(), Vec2::Zero());
  EXPECT_LT(fast.near_s, slow.near_s - 2.0);
  EXPECT_LT(fast.arrived_s, 15.0);
  EXPECT_GT(fast.max_speed, near_only.cruise_speed_m_s + 1.0);
  EXPECT_LE(fast.max_speed, s.far_cruise_speed_m_s + 0.05);
  EXPECT_LE(fast.max_accel, s.far_accel_m_s2 + 1e-9);
  EXPECT_LT(fast.overshoot, 0.1);
  // From within start_m: the same flight either way.
  const Flight a = fly(near_only, Vec2(0.0, 4.0), Vec2::Zero(), Vec2::Zero());
  const Flight b = fly(s, Vec2(0.0, 4.0), Vec2::Zero(), Vec2::Zero());
  EXPECT_EQ(a.arrived_s, b.arrived_s);
  EXPECT_EQ(a.max_accel, b.max_accel);
}

TEST(ReturnShaper, RejectsBadSettings) {
  const auto message = [](ReturnShaperSettings s) { return validate(s); };
  ReturnShaperSettings s;
  EXPECT_TRUE(validate(s).empty());
  s.jerk_m_s3 = 0.0;
  EXPECT_NE(message(s).find("jerk_m_s3"), std::string::npos);
  s = {};
  s.braking_accel_m_s2 = 0.5 * s.accel_m_s2;
  EXPECT_NE(message(s).find("braking_accel_m_s2"), std::string::npos);
  s = {};
  s.cruise_speed_m_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(s).find("cruise_speed_m_s"), std::string::npos);
  EXPECT_THROW(ReturnShaper{s}, std::invalid_argument);
  s = {};
  s.far.start_m = 5.0;  // full_m still infinite
  EXPECT_NE(message(s).find("far.full_m"), std::string::npos);
  s.far.full_m = 10.0;
  s.far_accel_m_s2 = 0.0;
  EXPECT_NE(message(s).find("far_accel_m_s2"), std::string::npos);
}

}  // namespace
}  // namespace so3nmpc
