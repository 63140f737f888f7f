#include "so3nmpc/control/return_shaper.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace so3nmpc {
namespace {

using Vec2 = Eigen::Vector2d;

struct Flight {
  double arrived_s = std::numeric_limits<double>::infinity();  ///< |d| < 5 cm, |u| < 5 cm/s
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
}

}  // namespace
}  // namespace so3nmpc
