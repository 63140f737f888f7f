// The reference governor on SO(3): engagement with hysteresis, paths that start at the anchor,
// approach R_d monotonically and respect the planned acceleration, the deliberate axis at exactly
// pi (geodesic with heading, smallest inertia without), stickiness against noise, tilt before
// heading, the feed-forward acceleration, the available-acceleration estimate, no allocation.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <random>
#include <utility>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/nmpc/reference_governor.hpp"
#include "testing/alloc_counter.hpp"
#include "testing/random_so3.hpp"

using namespace so3nmpc;
using namespace so3nmpc::nmpc;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kDt = 0.005;
constexpr int kN = 10;

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

AttitudeTarget hoverTarget() {
  AttitudeTarget t;
  t.thrust_N = firefly().mass() * kGravity;
  return t;
}

ReferenceGovernor makeGovernor(const GovernorSettings& s = {}) {
  return ReferenceGovernor(firefly(), s, firefly().params().omega_max_rad_s, kDt, kN);
}

/// The body axis the first planned step turns about (unit), from R_ref[0] to R_ref[1].
Vec3 firstAxis(const GovernedReference& g) {
  return so3::log(g.R_ref[0].transpose() * g.R_ref[1]).normalized();
}

TEST(ReferenceGovernor, EngagesAboveAndReleasesBelowWithHysteresis) {
  ReferenceGovernor g = makeGovernor();
  GovernedReference out;
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  const AttitudeTarget t = hoverTarget();
  EXPECT_FALSE(g.plan(so3::exp(Vec3(25 * kDeg, 0, 0)), Vec3::Zero(), t, lo, hi, &out));
  EXPECT_FALSE(g.engaged());
  EXPECT_TRUE(g.plan(so3::exp(Vec3(35 * kDeg, 0, 0)), Vec3::Zero(), t, lo, hi, &out));
  EXPECT_TRUE(g.engaged());
  // Still engaged between the release and engage angles...
  EXPECT_TRUE(g.plan(so3::exp(Vec3(20 * kDeg, 0, 0)), Vec3::Zero(), t, lo, hi, &out));
  // ... and below the release angle while the turn is still fast (it must be braked first) ...
  EXPECT_TRUE(g.plan(so3::exp(Vec3(8 * kDeg, 0, 0)), Vec3(-5.0, 0, 0), t, lo, hi, &out));
  // ... released below the release angle once braked.
  EXPECT_FALSE(g.plan(so3::exp(Vec3(8 * kDeg, 0, 0)), Vec3::Zero(), t, lo, hi, &out));
  EXPECT_FALSE(g.engaged());
  // With a free heading, a pure heading error is no error.
  AttitudeTarget free = t;
  free.free_heading = true;
  free.R_d = so3::exp(Vec3(0, 0, 2.0));
  EXPECT_FALSE(g.plan(Mat3::Identity(), Vec3::Zero(), free, lo, hi, &out));
  EXPECT_TRUE(g.plan(so3::exp(Vec3(0, 0, 1.0)) * so3::exp(Vec3(0.7, 0, 0)), Vec3::Zero(), free, lo,
                     hi, &out));
  GovernorSettings off;
  off.enabled = false;
  ReferenceGovernor d = makeGovernor(off);
  EXPECT_FALSE(d.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, lo, hi, &out));
}

TEST(ReferenceGovernor, PathStartsAtTheAnchorAndApproachesTheTargetWithinTheAcceleration) {
  std::mt19937 rng(3);
  const GovernorSettings gs;
  for (int trial = 0; trial < 30; ++trial) {
    ReferenceGovernor g = makeGovernor(gs);
    const Mat3 R = so3nmpc::testing::randomRotation(rng);
    AttitudeTarget t = hoverTarget();
    t.R_d = so3nmpc::testing::randomRotation(rng);
    const Vec3 omega = trial % 2 ? so3nmpc::testing::randomVec3(rng, 1.0) : Vec3::Zero();
    GovernedReference out;
    if (!g.plan(R, omega, t, firefly().fMin(), firefly().fMax(), &out)) {
      EXPECT_LE(so3::angle(R.transpose() * t.R_d), gs.engage_angle_rad);
      continue;
    }
    ASSERT_EQ(out.nodes, kN + 1);
    EXPECT_LT((out.R_ref[0] - R).cwiseAbs().maxCoeff(), 1e-12);
    double prev = so3::angle(out.R_ref[0].transpose() * t.R_d);
    for (int k = 1; k <= kN; ++k) {
      EXPECT_TRUE(so3::isRotation(out.R_ref[k], 1e-12));
      const double a = so3::angle(out.R_ref[k].transpose() * t.R_d);
      if (omega.norm() < 1e-9) {
        EXPECT_LE(a, prev + 1e-12) << "trial " << trial << " node " << k;
      }
      prev = a;
      // The reference rate integrates to the reference attitude (trapezoid, to O(dt^2)).
      const Vec3 step = so3::log(out.R_ref[k - 1].transpose() * out.R_ref[k]);
      EXPECT_LT((step - 0.5 * kDt * (out.omega_ref[k - 1] + out.omega_ref[k])).norm(), 2e-3);
      // The feed-forward acceleration is the rate's change over the interval.
      EXPECT_LT((out.alpha_ref[k - 1] * kDt - (out.omega_ref[k] - out.omega_ref[k - 1])).norm(),
                1e-12);
    }
  }
}

TEST(ReferenceGovernor, ExactlyUpsideDownFollowsTheHalfTurnAxisWhenTheHeadingMatters) {
  for (int axis = 0; axis < 2; ++axis) {
    ReferenceGovernor g = makeGovernor();
    GovernedReference out;
    const Vec3 e = Vec3::Unit(axis);
    ASSERT_TRUE(g.plan(so3::exp(M_PI * e), Vec3::Zero(), hoverTarget(), firefly().fMin(),
                       firefly().fMax(), &out));
    EXPECT_NEAR(std::abs(firstAxis(out).dot(e)), 1.0, 1e-9) << "axis " << axis;
    EXPECT_NEAR(out.theta_tilt, M_PI, 1e-9);
    EXPECT_NEAR(out.psi, 0.0, 1e-9);  // no heading lost
  }
  // Diagonal half-turn.
  ReferenceGovernor g = makeGovernor();
  GovernedReference out;
  const Vec3 d = Vec3(1, 1, 0).normalized();
  ASSERT_TRUE(g.plan(so3::exp(M_PI * d), Vec3::Zero(), hoverTarget(), firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_NEAR(std::abs(firstAxis(out).dot(d)), 1.0, 1e-9);
}

TEST(ReferenceGovernor, ExactlyUpsideDownWithFreeHeadingRollsAboutTheSmallestInertia) {
  // The Firefly's smallest inertia perpendicular to b3 is about body x: it rolls even when the
  // flip was a pitch, because the heading does not matter.
  ReferenceGovernor g = makeGovernor();
  GovernedReference out;
  AttitudeTarget t = hoverTarget();
  t.free_heading = true;
  ASSERT_TRUE(g.plan(so3::exp(Vec3(0, M_PI, 0)), Vec3::Zero(), t, firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_NEAR(std::abs(firstAxis(out).x()), 1.0, 1e-9);
  EXPECT_EQ(out.psi, 0.0);
}

TEST(ReferenceGovernor, AxisChoiceNearPiIsStickyAgainstNoise) {
  ReferenceGovernor g = makeGovernor();
  GovernedReference out;
  std::mt19937 rng(9);
  const Mat3 flip = so3::exp(Vec3(M_PI, 0, 0));
  ASSERT_TRUE(g.plan(flip, Vec3::Zero(), hoverTarget(), firefly().fMin(), firefly().fMax(), &out));
  const Vec3 first_W = flip * firstAxis(out);
  for (int i = 0; i < 50; ++i) {
    // Attitude noise of 0.3 deg per axis: the geodesic's own axis would point anywhere.
    const Mat3 noisy = flip * so3::exp(so3nmpc::testing::randomVec3(rng, 0.005));
    ASSERT_TRUE(
        g.plan(noisy, Vec3::Zero(), hoverTarget(), firefly().fMin(), firefly().fMax(), &out));
    const Vec3 axis_W = noisy * firstAxis(out);
    EXPECT_GT(axis_W.dot(first_W), 0.99) << "step " << i;
  }
}

TEST(ReferenceGovernor, TiltGoesBeforeHeading) {
  ReferenceGovernor g = makeGovernor();
  GovernedReference out;
  // Tilted 120 deg and turned 90 deg in heading.
  const Mat3 R = so3::exp(Vec3(0, 0, M_PI / 2)) * so3::exp(Vec3(120 * kDeg, 0, 0));
  ASSERT_TRUE(g.plan(R, Vec3::Zero(), hoverTarget(), firefly().fMin(), firefly().fMax(), &out));
  EXPECT_NEAR(out.theta_tilt, 120 * kDeg, 1e-9);
  EXPECT_EQ(out.psi, 0.0);
  // Level, but turned: the heading is planned.
  const Mat3 level = so3::exp(Vec3(0, 0, 100 * kDeg));
  ASSERT_TRUE(g.plan(level, Vec3::Zero(), hoverTarget(), firefly().fMin(), firefly().fMax(), &out));
  EXPECT_NEAR(out.theta_tilt, 0.0, 1e-9);
  EXPECT_NEAR(out.psi, -100 * kDeg, 1e-9);
  EXPECT_LT(out.omega_ref[kN].z(), 0.0);  // turning back towards heading 0
}

GovernorSettings midRange() {
  GovernorSettings s;
  s.altitude_saving_collective = false;
  return s;
}

/// Node 0's collective 0.3 rad from b3_d, turning fast, after a flip engaged the governor with a
/// 25 deg release angle (so it is within the release angle yet still engaged).
double thrustWithinWideRelease(GovernorSettings s, const AttitudeTarget& t) {
  s.release_angle_rad = 25 * kDeg;
  ReferenceGovernor h = makeGovernor(s);
  GovernedReference out;
  const bool engaged = h.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, firefly().fMin(),
                              firefly().fMax(), &out) &&
                       h.plan(so3::exp(Vec3(0.3, 0, 0)), Vec3(-5.0, 0, 0), t, firefly().fMin(),
                              firefly().fMax(), &out);
  EXPECT_TRUE(engaged);
  return engaged ? out.thrust[0] : std::numeric_limits<double>::quiet_NaN();
}

TEST(ReferenceGovernor, AsksForMidRangeThrustWhileTheThrustPointsAway) {
  ReferenceGovernor g = makeGovernor(midRange());
  GovernedReference out;
  AttitudeTarget t = hoverTarget();
  const double hover = t.thrust_N;
  const double mid = 6 * 0.5 * (firefly().params().f_min_N + firefly().params().f_max_N);
  t.thrust_N = 2.0 * hover;  // a falling vehicle's position loop asks for a lot
  ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_NEAR(out.thrust[0], mid, 1e-9);
  EXPECT_LT(mid, 2.0 * hover);
  // Still tilted beyond the release angle: mid-range, for the authority to brake the turn.
  ASSERT_TRUE(
      g.plan(so3::exp(Vec3(0.3, 0, 0)), Vec3::Zero(), t, firefly().fMin(), firefly().fMax(), &out));
  EXPECT_NEAR(out.thrust[0], mid, 1e-9);
  // Within the release angle (here 25 deg, still engaged because the rate is high): the
  // position loop's thrust, projected.
  EXPECT_NEAR(thrustWithinWideRelease(midRange(), t), 2.0 * hover * std::cos(0.3), 1e-9);
  // Upside down with inverted_thrust_fraction: that share of mid-range.
  GovernorSettings low = midRange();
  low.inverted_thrust_fraction = 0.5;
  ReferenceGovernor l = makeGovernor(low);
  ASSERT_TRUE(l.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_NEAR(out.thrust[0], 0.5 * mid, 1e-9);
  // Never more than asked for.
  t.thrust_N = 0.5 * hover;
  ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_NEAR(out.thrust[kN], 0.5 * hover, 1e-9);
}

TEST(AvailableAngularAcceleration, IsFeasibleTightAndOrderedByAxis) {
  const Vehicle& v = firefly();
  const double T = v.mass() * kGravity;
  const double roll = availableAngularAcceleration(v, v.fMin(), v.fMax(), T, Vec3::UnitX());
  const double pitch = availableAngularAcceleration(v, v.fMin(), v.fMax(), T, Vec3::UnitY());
  const double yaw = availableAngularAcceleration(v, v.fMin(), v.fMax(), T, Vec3::UnitZ());
  EXPECT_GT(roll, pitch);     // J_xx < J_yy
  EXPECT_GT(pitch, 5 * yaw);  // drag torque only
  EXPECT_GT(yaw, 0.0);
  // The least-norm allocation of [T; lambda J a] is inside the bounds with one rotor at a bound.
  const AllocationMatrix A = v.allocation();
  const Eigen::Matrix<double, Eigen::Dynamic, 4> pinv =
      A.transpose() * Eigen::Matrix4d(A * A.transpose()).inverse();
  for (const Vec3& a :
       {Vec3(Vec3::UnitX()), Vec3(Vec3::UnitY()), Vec3(Vec3(1, 1, 0).normalized())}) {
    const double lam = availableAngularAcceleration(v, v.fMin(), v.fMax(), T, a);
    Vec4 w;
    w << T, lam * (v.inertia() * a);
    const Eigen::VectorXd f = pinv * w;
    EXPECT_GE(f.minCoeff(), v.params().f_min_N - 1e-9);
    EXPECT_LE(f.maxCoeff(), v.params().f_max_N + 1e-9);
    EXPECT_TRUE(std::abs(f.minCoeff() - v.params().f_min_N) < 1e-9 ||
                std::abs(f.maxCoeff() - v.params().f_max_N) < 1e-9);
  }
  // A failed rotor takes authority away; a thrust no rotor set can give leaves none.
  RotorVec hi = v.fMax();
  hi(0) = 0.0;
  RotorVec lo = v.fMin();
  EXPECT_LT(availableAngularAcceleration(v, lo, hi, T, Vec3::UnitX()), roll);
  EXPECT_EQ(availableAngularAcceleration(v, v.fMin(), v.fMax(), 100.0, Vec3::UnitX()), 0.0);
}

TEST(ReferenceGovernor, PlanDoesNotAllocate) {
  ReferenceGovernor g = makeGovernor();
  GovernedReference out;
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  const AttitudeTarget t = hoverTarget();
  const Mat3 R = so3::exp(Vec3(2.0, 1.0, 0.5));
  so3nmpc::testing::AllocationGuard guard;
  for (int i = 0; i < 10; ++i) g.plan(R, Vec3(0.1 * i, 0, 0), t, lo, hi, &out);
  // A half-turn from rest (its own schedule) and its coast.
  g.reset();
  AttitudeTarget falling = t;
  falling.thrust_N = 0.95 * hi.sum();
  g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), falling, lo, hi, &out);
  g.plan(so3::exp(Vec3(95 * kDeg, 0, 0)), Vec3(-10, 0, 0), falling, lo, hi, &out);
  g.plan(so3::exp(Vec3(8 * kDeg, 0, 0)), Vec3(-3, 0, 0), falling, lo, hi, &out);
  EXPECT_TRUE(g.halfTurn());
  // A fast spin about b3: the spin target.
  g.reset();
  g.plan(so3::exp(Vec3(100 * kDeg, 0, 0)), Vec3(1, 0, 8), t, lo, hi, &out);
  EXPECT_TRUE(out.spin_target);
  // An overshoot past level (the cross rate kept) and the long way round.
  g.reset();
  const Vec3 toward(-1.0, 0.0, 0.0), across(0.0, 1.0, 0.0);  // about -x is toward up here
  g.plan(so3::exp(Vec3(1.9, 0, 0)), 16.0 * toward + 6.0 * across, t, lo, hi, &out);
  g.reset();
  g.plan(so3::exp(Vec3(60 * kDeg, 0, 0)), Vec3(14, 0, 0), t, lo, hi, &out);
  EXPECT_GT(out.theta_tilt, M_PI);
  g.plan(so3::exp(Vec3(100 * kDeg, 0, 0)), Vec3(14, 0, 0), t, lo, hi, &out);
  EXPECT_EQ(guard.count(), 0u);
}

TEST(GovernorSettings, ValidationNamesTheField) {
  GovernorSettings s;
  EXPECT_EQ(validate(s), "");
  s.release_angle_rad = 2 * s.engage_angle_rad;
  EXPECT_NE(validate(s).find("release_angle_rad"), std::string::npos);
  s = GovernorSettings{};
  s.tilt_deceleration_fraction = 0.0;
  EXPECT_NE(validate(s).find("tilt_deceleration_fraction"), std::string::npos);
  s = GovernorSettings{};
  s.tilt_acceleration_fraction = 2.5;
  EXPECT_NE(validate(s).find("tilt_acceleration_fraction"), std::string::npos);
  s = GovernorSettings{};
  s.braking_lead_s = -0.1;
  EXPECT_NE(validate(s).find("braking_lead_s"), std::string::npos);
  s = GovernorSettings{};
  s.release_rate_rad_s = 0.0;
  EXPECT_NE(validate(s).find("release_rate_rad_s"), std::string::npos);
  s = GovernorSettings{};
  s.rate_fraction = 1.5;
  EXPECT_NE(validate(s).find("rate_fraction"), std::string::npos);
  EXPECT_THROW(ReferenceGovernor(firefly(), s, Vec3::Ones(), kDt, kN), std::invalid_argument);
  EXPECT_THROW(ReferenceGovernor(firefly(), GovernorSettings{}, Vec3::Ones(), kDt, 0),
               std::invalid_argument);
  s = GovernorSettings{};
  s.spin.step_rad = 100 * kDeg;  // the target's error would pass 90 deg
  EXPECT_NE(validate(s).find("spin.step_rad"), std::string::npos);
  s = GovernorSettings{};
  s.spin.min_rate_rad_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validate(s).find("spin.min_rate_rad_s"), std::string::npos);
  s = GovernorSettings{};
  s.spin.exit_angle_rad = M_PI;
  EXPECT_NE(validate(s).find("spin.exit_angle_rad"), std::string::npos);
}

// Spinning fast about b3 far from b3_d, the nodes get one target: b3 turned step_rad toward b3_d
// in the plane of the two (all the way when nearer), the current spin as its rate; the path is
// still planned (its moments set the collective). Not near b3_d, not at a slow spin, not when off.
TEST(ReferenceGovernor, SpinTargetTurnsB3TowardB3dAndKeepsTheSpin) {
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  const AttitudeTarget t = hoverTarget();
  const Vec3 e3 = Vec3::UnitZ();
  const auto angle = [](const Vec3& a, const Vec3& b) {
    return std::acos(std::clamp(a.dot(b), -1.0, 1.0));
  };
  const auto planned = [&](const Mat3& R, const Vec3& w, const GovernorSettings& s = {}) {
    ReferenceGovernor g = makeGovernor(s);
    GovernedReference out;
    EXPECT_TRUE(g.plan(R, w, t, lo, hi, &out));
    return out;
  };
  const SpinTarget sp;
  const Mat3 R = so3::exp(Vec3(0, 0, 0.7)) * so3::exp(Vec3(100 * kDeg, 0, 0));
  GovernedReference out = planned(R, Vec3(1, -2, 8));
  ASSERT_TRUE(out.spin_target);
  const Vec3 b3 = R.col(2), b3_t = out.R_spin.col(2);
  EXPECT_NEAR(angle(b3, b3_t), sp.step_rad, 1e-9);
  EXPECT_NEAR(angle(b3_t, e3), 100 * kDeg - sp.step_rad, 1e-9);
  EXPECT_NEAR(b3_t.dot(b3.cross(e3)), 0.0, 1e-9);  // in the plane of b3 and b3_d
  EXPECT_TRUE(out.omega_spin.isApprox(Vec3(0, 0, 8)));
  EXPECT_TRUE(out.R_ref[0].isApprox(R, 1e-12));  // the path from the anchor, as ever
  EXPECT_LT((out.R_spin.transpose() * out.R_spin - Mat3::Identity()).norm(), 1e-12);
  // Nearer than the step: b3_d itself.
  out = planned(so3::exp(Vec3(50 * kDeg, 0, 0)), Vec3(0, 0, -6));
  ASSERT_TRUE(out.spin_target);
  EXPECT_NEAR(angle(out.R_spin.col(2), e3), 0.0, 1e-9);
  // Upside down (b3 x b3_d = 0) at a heading: turned about the plan's (sticky) tilt axis, as
  // its path's first step turns.
  const Mat3 R_up = so3::exp(Vec3(0, 0, 0.7)) * so3::exp(Vec3(M_PI, 0, 0));
  out = planned(R_up, Vec3(0, 0, 8));
  ASSERT_TRUE(out.spin_target);
  EXPECT_NEAR(angle(out.R_spin.col(2), e3), M_PI - sp.step_rad, 1e-9);
  const Vec3 path_step = out.R_ref[1].col(2) - R_up.col(2);
  EXPECT_GT(path_step.dot(out.R_spin.col(2) - R_up.col(2)), 0.0);
  // Within the exit angle of b3_d, at a slow spin, or switched off: the path alone.
  GovernorSettings wide;
  wide.release_angle_rad = 5 * kDeg;
  {
    ReferenceGovernor g = makeGovernor(wide);
    GovernedReference o;
    ASSERT_TRUE(g.plan(so3::exp(Vec3(40 * kDeg, 0, 0)), Vec3(0, 0, 8), t, lo, hi, &o));
    ASSERT_TRUE(g.plan(so3::exp(Vec3(15 * kDeg, 0, 0)), Vec3(0, 0, 8), t, lo, hi, &o));
    EXPECT_FALSE(o.spin_target);
  }
  EXPECT_FALSE(planned(R, Vec3(1, -2, 2.5)).spin_target);
  GovernorSettings off;
  off.spin.enabled = false;
  EXPECT_FALSE(planned(R, Vec3(1, -2, 8), off).spin_target);
  // Not with a failed rotor (no range).
  {
    ReferenceGovernor g = makeGovernor();
    GovernedReference o;
    RotorVec hi_failed = hi;
    hi_failed(0) = 0.0;
    ASSERT_TRUE(g.plan(R, Vec3(1, -2, 8), t, lo, hi_failed, &o));
    EXPECT_FALSE(o.spin_target);
  }
  // Hysteresis: entered only 5 deg above the exit angle and above min_rate_rad_s; once in, it
  // stays down to 0.8 min_rate_rad_s and the exit angle itself.
  {
    ReferenceGovernor g = makeGovernor(wide);
    GovernedReference o;
    const Mat3 R23 = so3::exp(Vec3(23 * kDeg, 0, 0)), R60 = so3::exp(Vec3(60 * kDeg, 0, 0));
    ASSERT_TRUE(g.plan(R60, Vec3(0, 0, 2.8), t, lo, hi, &o));
    EXPECT_FALSE(o.spin_target);  // engaged, but 2.8 rad/s: below min_rate_rad_s
    ASSERT_TRUE(g.plan(R23, Vec3(0, 0, 8), t, lo, hi, &o));
    EXPECT_FALSE(o.spin_target);  // 23 deg: below exit + 5
    ASSERT_TRUE(g.plan(R60, Vec3(0, 0, 8), t, lo, hi, &o));
    EXPECT_TRUE(o.spin_target);
    ASSERT_TRUE(g.plan(R23, Vec3(0, 0, 2.6), t, lo, hi, &o));
    EXPECT_TRUE(o.spin_target);  // in: 23 deg > 20, 2.6 > 0.8 x 3 rad/s
    ASSERT_TRUE(g.plan(R23, Vec3(0, 0, 2.2), t, lo, hi, &o));
    EXPECT_FALSE(o.spin_target);  // out below 2.4 rad/s ...
    ASSERT_TRUE(g.plan(R23, Vec3(0, 0, 2.6), t, lo, hi, &o));
    EXPECT_FALSE(o.spin_target);  // ... and not back in at 23 deg
  }
}

}  // namespace

namespace {

// Turning toward b3_d faster than the profile can brake before it, the path keeps the rate across
// its tilt axis (braked at overshoot_cross_braking_fraction of the largest tilt moment) instead
// of asking to zero it at once; slower, or with the option off, the cross rate is dropped.
TEST(ReferenceGovernor, AnOvershootKeepsTheRateAcrossTheTiltAxis) {
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  const AttitudeTarget t = hoverTarget();
  const Mat3 R = so3::exp(Vec3(1.9, 0.0, 0.0));  // 109 deg
  const auto planned = [&](const Vec3& w, const GovernorSettings& s = {}) {
    ReferenceGovernor g = makeGovernor(s);
    GovernedReference out;
    EXPECT_TRUE(g.plan(R, w, t, lo, hi, &out));
    return out;
  };
  const Vec3 a = firstAxis(planned(Vec3::Zero()));  // the tilt axis, toward b3_d
  const Vec3 c = Vec3::UnitZ().cross(a).normalized();
  ASSERT_NEAR(a.z(), 0.0, 1e-9);
  const auto crossAt = [&](const GovernedReference& g, int k) {
    const Vec3& w = g.omega_ref[static_cast<std::size_t>(k)];
    return w.dot(c);
  };
  const GovernorSettings s;
  const double top = maxTiltAcceleration(firefly(), lo, hi, a);
  ASSERT_GT(16.0 * 16.0, 2.0 * 0.8 * top * 1.9);  // 16 rad/s toward b3_d cannot stop there
  const GovernedReference fast = planned(16.0 * a + 6.0 * c);
  EXPECT_NEAR(crossAt(fast, 0), 6.0, 1e-6);
  EXPECT_TRUE(fast.R_ref[0].isApprox(R, 1e-12));
  // The kept rate is braked at the set share: the cross angle the path has turned after the
  // horizon is that of a rate falling linearly from 6 rad/s (the attitude, read back with log).
  const double T = kN * kDt, b = s.overshoot_cross_braking_fraction * top;
  const double ts = std::min(T, 6.0 / b);
  const Vec3 phi_N = so3::log(R.transpose() * fast.R_ref[kN]);
  EXPECT_NEAR(phi_N.dot(c), 6.0 * ts - 0.5 * b * ts * ts, 1e-9);
  // Rate and attitude describe the same path (the rate is Jr(phi) phi_dot, not phi_dot): the
  // step between nodes matches the mean of the node rates to the trapezoid's O(dt^2).
  for (int k = 1; k <= kN; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const Vec3 step = so3::log(fast.R_ref[kk - 1].transpose() * fast.R_ref[kk]);
    EXPECT_LT((step - 0.5 * kDt * (fast.omega_ref[kk - 1] + fast.omega_ref[kk])).norm(), 3e-4)
        << "node " << k;
  }
  // The path's attitude turns with the kept rate: b3 moves the way the cross rate carries it
  // (omega = c turns b3 toward R (c x e3)), across the straight tilt's plane.
  const GovernedReference straight = planned(16.0 * a + 6.0 * c, [] {
    GovernorSettings off;
    off.overshoot_cross_braking_fraction = 0.0;
    return off;
  }());
  EXPECT_NEAR(crossAt(straight, 0), 0.0, 1e-9);
  const Vec3 carried = R * c.cross(Vec3::UnitZ());
  EXPECT_GT((fast.R_ref[kN].col(2) - straight.R_ref[kN].col(2)).dot(carried), 0.05);
  // Slow toward b3_d: the profile brakes in time, the cross rate is dropped as before; also
  // just inside the overshoot threshold (v^2 = 2 0.6 a_top theta < 2 0.8 a_top theta).
  EXPECT_NEAR(crossAt(planned(2.0 * a + 6.0 * c), 0), 0.0, 1e-9);
  EXPECT_NEAR(crossAt(planned(std::sqrt(2.0 * 0.6 * top * 1.9) * a + 6.0 * c), 0), 0.0, 1e-9);
  // Turning away from b3_d: no overshoot either (with the long way off; on, the path goes round
  // about the rate's own axis: AFastTurnAwayGoesOnRoundTheLongWay).
  GovernorSettings no_round;
  no_round.long_way = false;
  EXPECT_NEAR(crossAt(planned(-16.0 * a + 6.0 * c, no_round), 0), 0.0, 1e-9);
  for (const double v : {-0.1, 2.5, std::numeric_limits<double>::quiet_NaN()}) {
    GovernorSettings bad;
    bad.overshoot_cross_braking_fraction = v;
    EXPECT_NE(validate(bad).find("overshoot_cross_braking_fraction"), std::string::npos) << v;
  }
}

// The overshoot is latched for the approach: once kept, the cross rate stays kept below the
// entry threshold (no keeping and dropping on alternate steps) until the turn toward b3_d is
// over; and it does not start within the release angle, where the tilt axis is ill-defined.
TEST(ReferenceGovernor, AnOvershootIsLatchedUntilTheApproachIsOver) {
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  const AttitudeTarget t = hoverTarget();
  const Mat3 R = so3::exp(Vec3(1.9, 0.0, 0.0));
  ReferenceGovernor probe = makeGovernor();
  GovernedReference out;
  ASSERT_TRUE(probe.plan(R, Vec3::Zero(), t, lo, hi, &out));
  const Vec3 a = firstAxis(out);
  const Vec3 c = Vec3::UnitZ().cross(a).normalized();
  const double top = maxTiltAcceleration(firefly(), lo, hi, a);
  const double slow = std::sqrt(2.0 * 0.6 * top * 1.9);  // below the entry threshold
  const auto crossOf = [&](const GovernedReference& g) { return g.omega_ref[0].dot(c); };
  ReferenceGovernor g = makeGovernor();
  ASSERT_TRUE(g.plan(R, 16.0 * a + 6.0 * c, t, lo, hi, &out));
  EXPECT_NEAR(crossOf(out), 6.0, 1e-6);
  ASSERT_TRUE(g.plan(R, slow * a + 6.0 * c, t, lo, hi, &out));
  EXPECT_NEAR(crossOf(out), 6.0, 1e-6) << "latched";
  ASSERT_TRUE(g.plan(R, -1.0 * a + 6.0 * c, t, lo, hi, &out));
  EXPECT_NEAR(crossOf(out), 0.0, 1e-9) << "the approach is over";
  ASSERT_TRUE(g.plan(R, slow * a + 6.0 * c, t, lo, hi, &out));
  EXPECT_NEAR(crossOf(out), 0.0, 1e-9) << "not re-entered below the threshold";
  // Within the release angle (5 deg) even a fast approach does not start one.
  ReferenceGovernor near = makeGovernor();
  ASSERT_TRUE(near.plan(R, 16.0 * a, t, lo, hi, &out));  // engage first (109 deg)
  const Mat3 R_near = so3::exp(Vec3(5.0 * kDeg, 0.0, 0.0));
  ASSERT_TRUE(near.plan(R_near, 16.0 * a + 6.0 * c, t, lo, hi, &out));  // same tilt axis a
  EXPECT_NEAR(crossOf(out), 0.0, 1e-9);
}

// Turning away from b3_d so fast that stopping would carry b3 below the horizon, the path goes on
// round the long way when that keeps b3 below the horizon for less time: 60 deg tilted, 14 rad/s
// away about roll (stopping would take it to 134 deg: 0.33 s below the horizon, against 0.23 s
// going on), it plans 300 deg on about -a from the current rate instead of braking it; mostly
// across the tilt axis it goes round on its own circle; slower (stopping above the horizon),
// spinning about b3, near the circle's lowest point, or with the option off, it stops and comes
// back.
TEST(ReferenceGovernor, AFastTurnAwayGoesOnRoundTheLongWay) {
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  const AttitudeTarget t = hoverTarget();
  const Mat3 R = so3::exp(Vec3(60.0 * kDeg, 0.0, 0.0));  // b3_d = e3 is reached about -x
  const auto planned = [&](const Vec3& w, const GovernorSettings& s = {}) {
    ReferenceGovernor g = makeGovernor(s);
    GovernedReference out;
    // Engage first (beyond 30 deg), then plan from the state under test.
    EXPECT_TRUE(g.plan(so3::exp(Vec3(40.0 * kDeg, 0.0, 0.0)), Vec3::Zero(), t, lo, hi, &out));
    EXPECT_TRUE(g.plan(R, w, t, lo, hi, &out));
    return std::make_pair(out, g);
  };
  const Vec3 away(14.0, 0.0, 0.0);  // +x: b3 tilts further from e3
  auto [on, g_on] = planned(away);
  EXPECT_NEAR(on.theta_tilt, 2.0 * M_PI - 60.0 * kDeg, 1e-6);
  // The path keeps turning the way it turns (the rate along +x is not braked to a reversal).
  EXPECT_GT(on.omega_ref[static_cast<std::size_t>(kN)].x(), 13.0);
  EXPECT_GT(so3::angle(on.R_ref[static_cast<std::size_t>(kN)].transpose() * R), 0.6);
  // Kept on the next step, now 100 deg tilted and still turning away (the choice is sticky), ...
  GovernedReference next;
  ASSERT_TRUE(g_on.plan(so3::exp(Vec3(100.0 * kDeg, 0.0, 0.0)), away, t, lo, hi, &next));
  EXPECT_NEAR(next.theta_tilt, 2.0 * M_PI - 100.0 * kDeg, 1e-6);
  // ... and over once past upside down: the short way again.
  ASSERT_TRUE(g_on.plan(so3::exp(Vec3(200.0 * kDeg, 0.0, 0.0)), away, t, lo, hi, &next));
  EXPECT_NEAR(next.theta_tilt, 160.0 * kDeg, 1e-6);
  // Spun up about b3 on the way round, it is dropped too (the spin target goes the short way).
  auto [spun, g_spun] = planned(away);
  ASSERT_NEAR(spun.theta_tilt, 2.0 * M_PI - 60.0 * kDeg, 1e-6);
  ASSERT_TRUE(g_spun.plan(so3::exp(Vec3(100.0 * kDeg, 0.0, 0.0)), away + Vec3(0.0, 0.0, 4.0), t,
                          lo, hi, &next));
  EXPECT_NEAR(next.theta_tilt, 100.0 * kDeg, 1e-6);
  const auto comesBack = [&](const GovernedReference& g) {
    return g.theta_tilt < M_PI && g.omega_ref[static_cast<std::size_t>(kN)].x() < 14.0 - 1.0;
  };
  EXPECT_TRUE(comesBack(planned(Vec3(6.0, 0.0, 0.0)).first));  // stops above the horizon
  EXPECT_TRUE(comesBack(planned(away + Vec3(0.0, 0.0, 4.0)).first));  // a fast spin about b3
  GovernorSettings off;
  off.long_way = false;
  // Mostly across a (8 across, 14 away): round on the circle b3 is on, about the rate's own
  // axis, to that circle's closest approach to b3_d, 303.6 deg on (it misses b3_d by 25 deg).
  {
    const Vec3 w = away + Vec3(0.0, 8.0, 0.0);
    const GovernedReference round = planned(w).first;
    EXPECT_NEAR(round.theta_tilt, 303.6225 * kDeg, 1e-5);
    EXPECT_LT((round.omega_ref[0] - w).norm(), 1e-9);  // all of the rate kept
    EXPECT_TRUE(comesBack(planned(w, off).first));
  }
  // Mostly across a near the circle's lowest point (130 deg, 5 away and 12 across: the lowest
  // point is 24.6 deg ahead, under kRoundBottomAhead): the turn comes back up by itself, the
  // ordinary plan. (Going on would be estimated quicker: 0.16 s below the horizon against 0.26.)
  {
    ReferenceGovernor g = makeGovernor();
    GovernedReference out;
    ASSERT_TRUE(g.plan(so3::exp(Vec3(40.0 * kDeg, 0.0, 0.0)), Vec3::Zero(), t, lo, hi, &out));
    ASSERT_TRUE(g.plan(so3::exp(Vec3(130.0 * kDeg, 0.0, 0.0)), Vec3(5.0, 12.0, 0.0), t, lo, hi,
                       &out));
    EXPECT_NEAR(out.theta_tilt, 130.0 * kDeg, 1e-6);
  }
  EXPECT_TRUE(comesBack(planned(away, off).first));
  // Armed below the spin target's threshold (3 rad/s), not at it.
  EXPECT_FALSE(comesBack(planned(away + Vec3(0.0, 0.0, 2.8)).first));
  EXPECT_TRUE(comesBack(planned(away + Vec3(0.0, 0.0, 3.0)).first));
  // Spun up past it on the way round: given up, the spin target takes over, and a yaw rate back
  // just under 3 rad/s does not arm it again (the target holds down to 0.8 x 3 rad/s), so a rate
  // near the threshold does not arm and drop it on alternate steps.
  {
    auto [armed, g] = planned(away + Vec3(0.0, 0.0, 2.8));
    ASSERT_GT(armed.theta_tilt, M_PI);
    GovernedReference out;
    const Mat3 R100 = so3::exp(Vec3(100.0 * kDeg, 0.0, 0.0));
    ASSERT_TRUE(g.plan(R100, away + Vec3(0.0, 0.0, 3.1), t, lo, hi, &out));
    EXPECT_NEAR(out.theta_tilt, 100.0 * kDeg, 1e-6);
    EXPECT_TRUE(out.spin_target);
    ASSERT_TRUE(g.plan(R100, away + Vec3(0.0, 0.0, 2.9), t, lo, hi, &out));
    EXPECT_NEAR(out.theta_tilt, 100.0 * kDeg, 1e-6);
    EXPECT_TRUE(out.spin_target);
  }
  // Where the spin target does not take over (20 deg, under its 25 deg entry tilt), a yaw rate
  // stepping across 3 rad/s does not arm and drop the way round on alternate steps: once given
  // up for the spin it is armed again only below 0.8 x 3 rad/s.
  {
    ReferenceGovernor g = makeGovernor();
    GovernedReference out;
    const Mat3 R20 = so3::exp(Vec3(20.0 * kDeg, 0.0, 0.0));
    const Vec3 fast(16.0, 0.0, 0.0);
    ASSERT_TRUE(g.plan(so3::exp(Vec3(40.0 * kDeg, 0.0, 0.0)), Vec3::Zero(), t, lo, hi, &out));
    ASSERT_TRUE(g.plan(R20, fast + Vec3(0.0, 0.0, 2.99), t, lo, hi, &out));
    ASSERT_NEAR(out.theta_tilt, 340.0 * kDeg, 1e-6);  // armed
    ASSERT_TRUE(g.plan(R20, fast + Vec3(0.0, 0.0, 3.01), t, lo, hi, &out));
    EXPECT_NEAR(out.theta_tilt, 20.0 * kDeg, 1e-6);  // given up
    EXPECT_FALSE(out.spin_target);
    ASSERT_TRUE(g.plan(R20, fast + Vec3(0.0, 0.0, 2.99), t, lo, hi, &out));
    EXPECT_NEAR(out.theta_tilt, 20.0 * kDeg, 1e-6);  // not armed again
    ASSERT_TRUE(g.plan(R20, fast + Vec3(0.0, 0.0, 2.3), t, lo, hi, &out));
    EXPECT_NEAR(out.theta_tilt, 340.0 * kDeg, 1e-6);  // well under the threshold: armed
  }
  // Not with a rotor lost, and given up if one is lost on the way.
  RotorVec hi_failed = hi;
  hi_failed(1) = 0.0;
  {
    ReferenceGovernor g = makeGovernor();
    GovernedReference out;
    ASSERT_TRUE(g.plan(R, away, t, lo, hi_failed, &out));
    EXPECT_LT(out.theta_tilt, M_PI);
    auto [armed, g_armed] = planned(away);
    ASSERT_GT(armed.theta_tilt, M_PI);
    ASSERT_TRUE(g_armed.plan(so3::exp(Vec3(100.0 * kDeg, 0.0, 0.0)), away, t, lo, hi_failed, &out));
    EXPECT_NEAR(out.theta_tilt, 100.0 * kDeg, 1e-6);
  }
  // Given up when the turn comes back after all (no loop planned from near b3_d), and forgotten
  // by reset().
  {
    auto [armed, g] = planned(away);
    ASSERT_GT(armed.theta_tilt, M_PI);
    GovernedReference out;
    ASSERT_TRUE(g.plan(so3::exp(Vec3(100.0 * kDeg, 0.0, 0.0)), Vec3(-8.0, 0.0, 0.0), t, lo, hi,
                       &out));
    EXPECT_NEAR(out.theta_tilt, 100.0 * kDeg, 1e-6);
    auto [armed2, g2] = planned(away);
    ASSERT_GT(armed2.theta_tilt, M_PI);
    g2.reset();
    // 100 deg, turning away at 6 rad/s: stopping costs less time below the horizon (not armed).
    ASSERT_TRUE(g2.plan(so3::exp(Vec3(100.0 * kDeg, 0.0, 0.0)), Vec3(6.0, 0.0, 0.0), t, lo, hi,
                        &out));
    EXPECT_NEAR(out.theta_tilt, 100.0 * kDeg, 1e-6);
  }
  // Arming ends a half-turn schedule: its collective lead would read the rate toward upside down
  // as turning up. Half-turn from rest at pi, then 95 deg turning further down at 10 rad/s.
  {
    AttitudeTarget falling = t;
    falling.thrust_N = 0.95 * hi.sum();
    ReferenceGovernor g = makeGovernor();
    GovernedReference out;
    ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), falling, lo, hi, &out));
    ASSERT_TRUE(g.halfTurn());
    ASSERT_TRUE(g.plan(so3::exp(Vec3(95 * kDeg, 0, 0)), Vec3(10.0, 0, 0), falling, lo, hi, &out));
    ASSERT_GT(out.theta_tilt, M_PI);  // the long way
    EXPECT_FALSE(g.halfTurn());
    EXPECT_EQ(out.thrust[0], 0.0);  // thrust pointing down: no collective asked for
  }
}

// A slow turn away near upside down goes on round too. The way on is estimated sped up from the
// present rate, as the path's profile flies it: 150 deg tilted, 4 rad/s straight away, going on
// (through upside down) keeps b3 below the horizon for less time than stopping and coming back,
// which at 4 rad/s held it would not. Mostly across its tilt axis near its circle's lowest point
// (157 deg, 1 rad/s away and 2.5 across, as sweep case 883 at a quarter of the gyro range), the
// slow turn is taken round as well; at twice the rate (over kRoundBottomMinRate) it is left to
// the ordinary plan, which stops it and comes back, and stays left once slowed.
TEST(ReferenceGovernor, ASlowTurnAwayNearUpsideDownGoesOnRound) {
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  const AttitudeTarget t = hoverTarget();
  const auto planned = [&](double tilt_deg, const Vec3& w) {
    ReferenceGovernor g = makeGovernor();
    GovernedReference out;
    EXPECT_TRUE(g.plan(so3::exp(Vec3(40.0 * kDeg, 0.0, 0.0)), Vec3::Zero(), t, lo, hi, &out));
    EXPECT_TRUE(g.plan(so3::exp(Vec3(tilt_deg * kDeg, 0.0, 0.0)), w, t, lo, hi, &out));
    return out;
  };
  // Straight away at 4 rad/s: on through upside down, 210 deg to go (held at the present rate,
  // going on was estimated at about 0.5 s below the horizon against 0.3 s back); at 1 rad/s
  // stopping is quicker.
  EXPECT_NEAR(planned(150.0, Vec3(4.0, 0.0, 0.0)).theta_tilt, 210.0 * kDeg, 1e-6);
  EXPECT_NEAR(planned(150.0, Vec3(1.0, 0.0, 0.0)).theta_tilt, 150.0 * kDeg, 1e-6);
  // Across near the lowest point: round on its circle (189 deg to its closest approach) at
  // 2.7 rad/s, back at 5.4 rad/s.
  const Vec3 across(1.0, 2.5, 0.0);
  EXPECT_GT(planned(157.0, across).theta_tilt, M_PI);
  EXPECT_NEAR(planned(157.0, 2.0 * across).theta_tilt, 157.0 * kDeg, 1e-6);
  // A fast turn left to the ordinary plan stays left while that plan brakes it through the slow
  // rates (sweep case 974): the same slow turn after the fast one is not taken round.
  ReferenceGovernor g = makeGovernor();
  GovernedReference out;
  ASSERT_TRUE(g.plan(so3::exp(Vec3(40.0 * kDeg, 0.0, 0.0)), Vec3::Zero(), t, lo, hi, &out));
  const Mat3 R157 = so3::exp(Vec3(157.0 * kDeg, 0.0, 0.0));
  ASSERT_TRUE(g.plan(R157, 2.0 * across, t, lo, hi, &out));
  ASSERT_NEAR(out.theta_tilt, 157.0 * kDeg, 1e-6);
  ASSERT_TRUE(g.plan(R157, across, t, lo, hi, &out));
  EXPECT_NEAR(out.theta_tilt, 157.0 * kDeg, 1e-6);
  // ... until the governor is reset.
  g.reset();
  ASSERT_TRUE(g.plan(so3::exp(Vec3(40.0 * kDeg, 0.0, 0.0)), Vec3::Zero(), t, lo, hi, &out));
  ASSERT_TRUE(g.plan(R157, across, t, lo, hi, &out));
  EXPECT_GT(out.theta_tilt, M_PI);
}

// Sinking near level in a yaw spin (|T_d| at the position loop's cap, b3 within 30 deg of up,
// |omega_z| >= 2 rad/s, roll/pitch rate <= 3 rad/s): the plan asks for full collective on every
// node (SinkCollective); not without the spin, with a faster roll/pitch rate, tilted further,
// when the position loop asks for less, or with it off; under the spin target up to 45 deg, or
// with the top of b3's nutation cone within 55 deg of up whatever the roll/pitch rate (with or
// without the spin target).
TEST(ReferenceGovernor, ASinkingSpinNearLevelAsksForFullCollective) {
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  AttitudeTarget t = hoverTarget();
  t.thrust_N = 0.95 * hi.sum();
  const auto full = [&](double tilt_deg, const Vec3& w, const AttitudeTarget& target,
                        const GovernorSettings& s = {}, const RotorVec& top = RotorVec()) {
    const RotorVec& f_max = top.size() > 0 ? top : hi;
    ReferenceGovernor g = makeGovernor(s);
    GovernedReference out;
    // Engaged far from b3_d and turning fast (no first coast), then near level.
    EXPECT_TRUE(g.plan(so3::exp(Vec3(60.0 * kDeg, 0.0, 0.0)), Vec3(-6, 0, 6), target, lo, f_max,
                       &out));
    EXPECT_FALSE(out.full_collective);  // 60 deg: too far from up
    EXPECT_TRUE(g.plan(so3::exp(Vec3(tilt_deg * kDeg, 0.0, 0.0)), w, target, lo, f_max, &out));
    return out.full_collective;
  };
  const Vec3 spin(1.5, -2.0, -5.0);  // 2.5 rad/s across, 5 rad/s about b3
  EXPECT_TRUE(full(15.0, spin, t));
  EXPECT_TRUE(full(18.0, spin, t));
  // Under the spin target (tilted beyond its 20 deg exit, spinning faster than 3 rad/s): up to
  // spin_target_max_tilt (45 deg), with the same gates.
  const auto under_spin = [&](double tilt_deg, const Vec3& w, const GovernorSettings& s = {}) {
    ReferenceGovernor g = makeGovernor(s);
    GovernedReference out;
    EXPECT_TRUE(g.plan(so3::exp(Vec3(60.0 * kDeg, 0.0, 0.0)), w, t, lo, hi, &out));
    EXPECT_FALSE(out.full_collective);  // 60 deg: too far from up
    EXPECT_TRUE(g.plan(so3::exp(Vec3(tilt_deg * kDeg, 0.0, 0.0)), w, t, lo, hi, &out));
    EXPECT_TRUE(out.spin_target);
    return out.full_collective;
  };
  const Vec3 fast_spin(1.5, -2.0, -8.0);
  GovernorSettings no_cone;  // the tilt gate alone
  no_cone.sink.spin_target_max_cone_rad = 0.0;
  EXPECT_TRUE(under_spin(30.0, fast_spin, no_cone));
  EXPECT_TRUE(under_spin(44.0, fast_spin, no_cone));
  EXPECT_FALSE(under_spin(50.0, fast_spin, no_cone));               // beyond 45 deg
  EXPECT_FALSE(under_spin(30.0, Vec3(2.5, -2.5, -8.0), no_cone));  // 3.5 rad/s across
  GovernorSettings no_spin_full = no_cone;
  no_spin_full.sink.spin_target_max_tilt_rad = 0.0;
  EXPECT_FALSE(under_spin(30.0, fast_spin, no_spin_full));
  // Or with the top of b3's nutation cone (the angle of h from up plus the cone's half-angle)
  // within 55 deg, whatever the cross rate, spinning at most 11 rad/s: at 50 deg of tilt this
  // spin's cone reaches 51 deg (h is 43 deg from up, the cone 8 deg wide) ...
  EXPECT_TRUE(under_spin(50.0, fast_spin));
  EXPECT_TRUE(under_spin(30.0, Vec3(2.5, -2.5, -8.0)));  // 33 deg
  EXPECT_FALSE(under_spin(58.0, fast_spin));              // 59 deg
  // ... tilted 30 deg but swinging at 10 rad/s across, 62 deg ...
  EXPECT_FALSE(under_spin(30.0, Vec3(10.0, 0.0, -8.0)));
  // ... and not spinning faster than cone_max_spin_rad_s, nor with the cone gate off.
  EXPECT_FALSE(under_spin(30.0, Vec3(2.5, -2.5, -12.0)));
  GovernorSettings any_spin;
  any_spin.sink.cone_max_spin_rad_s = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(under_spin(30.0, Vec3(2.5, -2.5, -12.0), any_spin));
  // A rate that is not a number keeps it shut (the plain tilt gate fails closed too).
  EXPECT_FALSE(under_spin(30.0, Vec3(std::nan(""), -2.0, -8.0)));
  GovernorSettings bad_cone;
  bad_cone.sink.spin_target_max_cone_rad = -0.1;
  EXPECT_NE(validate(bad_cone).find("sink.spin_target_max_cone_rad"), std::string::npos);
  bad_cone = GovernorSettings{};
  bad_cone.sink.cone_max_spin_rad_s = std::nan("");
  EXPECT_NE(validate(bad_cone).find("sink.cone_max_spin_rad_s"), std::string::npos);
  GovernorSettings bad_spin;
  bad_spin.sink.spin_target_max_tilt_rad = M_PI / 2;
  EXPECT_NE(validate(bad_spin).find("sink.spin_target_max_tilt_rad"), std::string::npos);
  GovernorSettings tilt_only;  // the tilt and cross-rate gates alone
  tilt_only.sink.max_cone_rad = 0.0;
  GovernorSettings narrow = tilt_only;  // (beyond 20 deg the spin target applies anyway)
  narrow.sink.max_tilt_rad = 10.0 * kDeg;
  EXPECT_FALSE(full(15.0, spin, t, narrow));            // beyond max_tilt
  EXPECT_FALSE(full(15.0, Vec3(1.5, -2.0, -1.0), t));  // spinning slower than 2 rad/s
  EXPECT_FALSE(full(15.0, Vec3(2.5, -2.5, -5.0), t, tilt_only));  // 3.5 rad/s across
  // With the cone gate (max_cone_rad) whatever the cross rate: that swing's cone reaches 26
  // deg, 6 rad/s across 51 deg; 10 rad/s across 74 deg does not.
  EXPECT_TRUE(full(15.0, Vec3(2.5, -2.5, -5.0), t));
  EXPECT_TRUE(full(15.0, Vec3(6.0, 0.0, -5.0), t));
  EXPECT_FALSE(full(15.0, Vec3(10.0, 0.0, -5.0), t));
  AttitudeTarget hover = t;
  hover.thrust_N = 0.8 * hi.sum();
  EXPECT_FALSE(full(15.0, spin, hover));  // not asking for (nearly) all of it
  GovernorSettings off = tilt_only;
  off.sink.max_tilt_rad = 0.0;
  EXPECT_FALSE(full(15.0, spin, t, off));
  GovernorSettings cone_only;
  cone_only.sink.max_tilt_rad = 0.0;
  EXPECT_TRUE(full(15.0, spin, t, cone_only));  // 20 deg
  GovernorSettings bad_sink_cone;
  bad_sink_cone.sink.max_cone_rad = M_PI / 2;
  EXPECT_NE(validate(bad_sink_cone).find("sink.max_cone_rad"), std::string::npos);
  // A failed rotor: U_ss = f_max would drive the one opposite it.
  RotorVec failed = hi;
  failed(0) = 0.0;
  EXPECT_FALSE(full(15.0, spin, t, {}, failed));
  // While coasting through level (tilt under 10 deg, roll/pitch slower than 0.5 rad/s) too.
  EXPECT_TRUE(full(5.0, Vec3(0.3, 0.2, 5.0), t));
  EXPECT_FALSE(full(5.0, Vec3(0.3, 0.2, 1.8), t));  // coasting, but spinning slower than 2
  GovernorSettings bad;
  bad.sink.max_tilt_rad = M_PI / 2;
  EXPECT_NE(validate(bad).find("sink.max_tilt_rad"), std::string::npos);
  bad = GovernorSettings{};
  bad.sink.min_spin_rad_s = -1.0;
  EXPECT_NE(validate(bad).find("sink.min_spin_rad_s"), std::string::npos);
  bad = GovernorSettings{};
  bad.sink.max_cross_rate_rad_s = std::nan("");
  EXPECT_NE(validate(bad).find("sink.max_cross_rate_rad_s"), std::string::npos);
}

// Nearly level, falling (|T_d| at the position loop's cap) and still engaged by a yaw spin: the
// plan coasts again (every rotor at f_max, the rates held) whenever the roll/pitch rate is slow,
// even after the engagement's first coast; not with a faster roll/pitch rate or with it off.
TEST(ReferenceGovernor, ALevelFallingSpinCoastsAgainAtFullCollective) {
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  const double full = hi.sum();
  AttitudeTarget t = hoverTarget();
  t.thrust_N = 0.95 * full;
  const Mat3 level = so3::exp(Vec3(5.0 * kDeg, 0.0, 0.0));
  const auto planned = [&](const Vec3& w, const GovernorSettings& s = {}) {
    ReferenceGovernor g = makeGovernor(s);
    GovernedReference out;
    // Engaged far from b3_d, turning fast (no first coast there), then nearly level.
    EXPECT_TRUE(g.plan(so3::exp(Vec3(60.0 * kDeg, 0.0, 0.0)), Vec3(-6, 0, 6), t, lo, hi, &out));
    EXPECT_TRUE(g.plan(level, w, t, lo, hi, &out));
    return out;
  };
  const Vec3 slow(0.3, 0.2, 5.0);
  const GovernedReference c = planned(slow);
  EXPECT_EQ(c.thrust[0], full);
  EXPECT_TRUE(c.omega_ref[static_cast<std::size_t>(kN)].isApprox(slow, 1e-12));
  EXPECT_TRUE(c.alpha_ref[0].isZero(0.0));
  EXPECT_LT(planned(Vec3(0.8, 0.0, 5.0)).thrust[0], full);  // rolling faster than 0.5 rad/s
  GovernorSettings off;
  off.coast_repeat_rate_rad_s = 0.0;
  EXPECT_LT(planned(slow, off).thrust[0], full);
  // Any number of times: after a coast has ended (|T_d| dropped), slow and falling again.
  {
    ReferenceGovernor g = makeGovernor();
    GovernedReference out;
    ASSERT_TRUE(g.plan(so3::exp(Vec3(60.0 * kDeg, 0, 0)), Vec3(-6, 0, 6), t, lo, hi, &out));
    ASSERT_TRUE(g.plan(level, slow, t, lo, hi, &out));
    ASSERT_EQ(out.thrust[0], full);
    AttitudeTarget hover = t;
    hover.thrust_N = firefly().mass() * kGravity;
    ASSERT_TRUE(g.plan(level, slow, hover, lo, hi, &out));
    EXPECT_LT(out.thrust[0], full);
    ASSERT_TRUE(g.plan(level, slow, t, lo, hi, &out));
    EXPECT_EQ(out.thrust[0], full);
  }
  for (const double v : {-0.1, std::numeric_limits<double>::quiet_NaN()}) {
    GovernorSettings bad;
    bad.coast_repeat_rate_rad_s = v;
    EXPECT_NE(validate(bad).find("coast_repeat_rate_rad_s"), std::string::npos) << v;
  }
}

// Braking is planned braking_lead_s early: from the same state, the plan with a lead reaches the
// goal with a smaller rate (and has started braking earlier).
TEST(ReferenceGovernor, BrakingLeadStartsTheBrakingEarlier) {
  GovernorSettings no_lead;
  no_lead.braking_lead_s = 0.0;
  GovernorSettings lead;
  lead.braking_lead_s = 0.05;
  ReferenceGovernor a = makeGovernor(no_lead), b = makeGovernor(lead);
  GovernedReference pa, pb;
  // 60 deg to go at 8 rad/s: without the lead there is still room to speed up, with it the
  // profile must already brake.
  const Mat3 R = so3::exp(Vec3(60 * kDeg, 0, 0));
  const Vec3 omega(-8.0, 0, 0);
  ASSERT_TRUE(a.plan(R, omega, hoverTarget(), firefly().fMin(), firefly().fMax(), &pa));
  ASSERT_TRUE(b.plan(R, omega, hoverTarget(), firefly().fMin(), firefly().fMax(), &pb));
  EXPECT_LT(pb.omega_ref[kN].norm(), pa.omega_ref[kN].norm() - 0.1);
  EXPECT_GT(pb.tilt_left[kN], pa.tilt_left[kN]);
}

}  // namespace

namespace {

TEST(MaxTiltAcceleration, IsTheOneSidedMomentOverTheInertia) {
  const Vehicle& v = firefly();
  const double l = v.params().rotors[1].position_B.norm(), fmax = v.params().f_max_N;
  const Mat3& J = v.inertia();
  // Roll: rotors at +30, +90, +150 deg (levers l/2, l, l/2) at f_max, the others at 0.
  EXPECT_NEAR(maxTiltAcceleration(v, v.fMin(), v.fMax(), Vec3::UnitX()), 2 * l * fmax / J(0, 0),
              1e-9);
  // Pitch: levers l cos 30 on the four rotors off the y axis, two of them at f_max.
  EXPECT_NEAR(maxTiltAcceleration(v, v.fMin(), v.fMax(), Vec3::UnitY()),
              2 * l * std::cos(30 * kDeg) * fmax / J(1, 1), 1e-9);
  // More than the least-norm estimate at any collective (that one keeps yaw neutral).
  const double mid = 3 * (v.params().f_min_N + v.params().f_max_N);
  EXPECT_GT(maxTiltAcceleration(v, v.fMin(), v.fMax(), Vec3::UnitX()),
            availableAngularAcceleration(v, v.fMin(), v.fMax(), mid, Vec3::UnitX()));
  // A failed rotor (bounds [0, 0]) takes its lever away, in both directions.
  RotorVec hi = v.fMax();
  hi(1) = 0.0;  // the +90 deg rotor
  EXPECT_NEAR(maxTiltAcceleration(v, v.fMin(), hi, Vec3::UnitX()), l * fmax / J(0, 0), 1e-9);
  EXPECT_NEAR(maxTiltAcceleration(v, v.fMin(), hi, -Vec3::UnitX()), l * fmax / J(0, 0), 1e-9);
}

// The altitude-saving schedule (the default): upside down it asks for no collective (the
// feed-forward allocation then gives just what the moment needs), beyond the release angle with
// the thrust pointing up for the position loop's |T_d|, within it for |T_d| projected.
TEST(ReferenceGovernor, SavingScheduleAsksForLittleThrustUpsideDownAndForTdOnceItPointsUp) {
  ASSERT_TRUE(GovernorSettings{}.altitude_saving_collective);
  ReferenceGovernor g = makeGovernor();
  GovernedReference out;
  AttitudeTarget t = hoverTarget();
  t.thrust_N = 2.0 * t.thrust_N;
  ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_EQ(out.thrust[0], 0.0);
  ASSERT_TRUE(
      g.plan(so3::exp(Vec3(1.0, 0, 0)), Vec3::Zero(), t, firefly().fMin(), firefly().fMax(), &out));
  EXPECT_EQ(out.thrust[0], t.thrust_N);
  EXPECT_NEAR(thrustWithinWideRelease(GovernorSettings{}, t), t.thrust_N * std::cos(0.3), 1e-9);
}

// The saving profile's accelerations, in shares of the largest moment about the tilt axis:
// boost in the first band of a half-turn, the acceleration share after it, the reversal share
// against a rotation away from b3_d.
TEST(ReferenceGovernor, SavingProfileBoostsThenTurnsAtItsShareAndStopsAReversalWithAll) {
  GovernorSettings s;
  s.half_turn.enabled = false;  // its own schedule: the next test
  const double top = maxTiltAcceleration(firefly(), firefly().fMin(), firefly().fMax(),
                                         Vec3::UnitX());
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  GovernedReference out;
  {
    ReferenceGovernor g = makeGovernor(s);
    ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), hoverTarget(), lo, hi, &out));
    EXPECT_NEAR(out.alpha_ref[0].norm(), s.saving_boost_fraction * top, 1e-6 * top);
  }
  {
    GovernorSettings no_boost = s;
    no_boost.saving_boost_band_rad = 0.0;
    ReferenceGovernor g = makeGovernor(no_boost);
    ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), hoverTarget(), lo, hi, &out));
    EXPECT_NEAR(out.alpha_ref[0].norm(), s.saving_acceleration_fraction * top, 1e-6 * top);
  }
  {
    ReferenceGovernor g = makeGovernor();
    ASSERT_TRUE(g.plan(so3::exp(Vec3(-120 * kDeg, 0, 0)), Vec3::Zero(), hoverTarget(), lo, hi,
                       &out));
    EXPECT_NEAR(out.alpha_ref[0].norm(), s.saving_acceleration_fraction * top, 1e-6 * top);
  }
  {
    // Tilted 60 deg about x and turning further away at 6 rad/s.
    ReferenceGovernor g = makeGovernor();
    ASSERT_TRUE(
        g.plan(so3::exp(Vec3(60 * kDeg, 0, 0)), Vec3(6.0, 0, 0), hoverTarget(), lo, hi, &out));
    EXPECT_NEAR(out.alpha_ref[0].norm(), s.saving_reversal_fraction * top, 1e-6 * top);
    EXPECT_LT(out.alpha_ref[0].x(), 0.0);
  }
}

}  // namespace

namespace {

// Upside down the saving schedule asks for no collective; the heading profile must still brake a
// yaw spin (its authority is estimated at mid-range there, not at zero collective).
TEST(ReferenceGovernor, SavingScheduleStillBrakesAYawSpinUpsideDown) {
  ReferenceGovernor g = makeGovernor();
  GovernedReference out;
  const double spin = 3.0;
  ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3(0, 0, spin), hoverTarget(), firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_NEAR(out.omega_ref[0].z(), spin, 1e-12);
  EXPECT_LT(std::abs(out.omega_ref[kN].z()), spin - 0.1);
}

// Coasting through level: once the tilt left is small, the rate moderate and |T_d| near the
// rotors' sum, the plan holds the body rate with every rotor at f_max, keeps doing so past level
// up to the end angle, and only once per engagement; on at the default (10 / 30 deg).
TEST(ReferenceGovernor, CoastsThroughLevelAtFullCollectiveOncePerEngagement) {
  EXPECT_NEAR(GovernorSettings{}.coast_start_angle_rad, 10.0 * kDeg, 1e-12);
  GovernorSettings s;
  s.coast_start_angle_rad = 10.0 * kDeg;
  s.coast_end_angle_rad = 30.0 * kDeg;
  ReferenceGovernor g = makeGovernor(s);
  const double full = firefly().fMax().sum();
  AttitudeTarget t = hoverTarget();
  t.thrust_N = 0.95 * full;  // the position loop at its cap: falling
  GovernedReference out;
  // Engage upside down, then arrive 8 deg before level turning at 3 rad/s.
  ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, firefly().fMin(),
                     firefly().fMax(), &out));
  const Vec3 w(-3.0, 0, 0);
  ASSERT_TRUE(g.plan(so3::exp(Vec3(8.0 * kDeg, 0, 0)), w, t, firefly().fMin(), firefly().fMax(),
                     &out));
  for (int k = 0; k <= kN; ++k) {
    EXPECT_EQ(out.thrust[static_cast<std::size_t>(k)], full);
    EXPECT_TRUE(out.omega_ref[static_cast<std::size_t>(k)].isApprox(w, 1e-12));
    EXPECT_TRUE(out.alpha_ref[static_cast<std::size_t>(k)].isZero(0.0));
  }
  EXPECT_TRUE(out.R_ref[kN].isApprox(so3::exp(Vec3(8.0 * kDeg, 0, 0)) * so3::exp(kN * kDt * w),
                                     1e-12));
  // Past level, 20 deg the other way: still coasting (the end angle is 30 deg).
  ASSERT_TRUE(g.plan(so3::exp(Vec3(-20.0 * kDeg, 0, 0)), w, t, firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_EQ(out.thrust[0], full);
  EXPECT_TRUE(out.omega_ref[kN].isApprox(w, 1e-12));
  // 32 deg past: the coast is over and the plan brakes the rate (turns back toward level).
  ASSERT_TRUE(g.plan(so3::exp(Vec3(-32.0 * kDeg, 0, 0)), w, t, firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_GT(out.omega_ref[kN].x(), w.x() + 0.5);
  // Back inside the start angle in the same engagement: no second coast.
  // (2 rad/s: above the release rate, so the governor is still engaged.)
  ASSERT_TRUE(g.plan(so3::exp(Vec3(-8.0 * kDeg, 0, 0)), Vec3(2.0, 0, 0), t, firefly().fMin(),
                     firefly().fMax(), &out));
  EXPECT_FALSE(out.omega_ref[kN].isApprox(Vec3(2.0, 0, 0), 1e-9));
  // A fresh engagement that arrives too fast, or with |T_d| well below the cap, does not coast.
  for (const auto& [rate, thrust] : {std::pair{6.0, 0.95 * full}, std::pair{3.0, 0.5 * full}}) {
    g.reset();
    t.thrust_N = thrust;
    ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, firefly().fMin(),
                       firefly().fMax(), &out));
    ASSERT_TRUE(g.plan(so3::exp(Vec3(8.0 * kDeg, 0, 0)), Vec3(-rate, 0, 0), t, firefly().fMin(),
                       firefly().fMax(), &out));
    EXPECT_LT(out.thrust[0], full) << "rate " << rate << ", thrust " << thrust;
  }
  GovernorSettings bad = s;
  bad.coast_end_angle_rad = 5.0 * kDeg;
  EXPECT_NE(validate(bad).find("coast_end_angle_rad"), std::string::npos);
  bad = s;
  bad.coast_thrust_fraction = 1.5;
  EXPECT_NE(validate(bad).find("coast_thrust_fraction"), std::string::npos);
  bad = GovernorSettings{};
  bad.input_weight_factor = 0.0;
  EXPECT_NE(validate(bad).find("input_weight_factor"), std::string::npos);
}

}  // namespace

namespace {

// The half-turn schedule: chosen once per engagement, for a start within its band of upside down
// and slower than its rate bound; its shares, collective lead and input weight apply until the
// coast through level is over.
TEST(ReferenceGovernor, HalfTurnScheduleFromRestOnlyAndEndsAfterTheCoast) {
  const GovernorSettings s;
  const HalfTurnSchedule& h = s.half_turn;
  ASSERT_TRUE(h.enabled);
  const RotorVec lo = firefly().fMin(), hi = firefly().fMax();
  const double top = maxTiltAcceleration(firefly(), lo, hi, Vec3::UnitX());
  const double full = hi.sum();
  AttitudeTarget t = hoverTarget();
  t.thrust_N = 0.95 * full;  // falling: the position loop at its cap
  GovernedReference out;
  ReferenceGovernor g = makeGovernor(s);
  ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, lo, hi, &out));
  EXPECT_TRUE(g.halfTurn());
  EXPECT_EQ(g.inputWeightFactor(), h.input_weight_factor);
  EXPECT_NEAR(out.alpha_ref[0].norm(), h.boost_fraction * top, 1e-6 * top);
  EXPECT_EQ(out.thrust[0], 0.0);  // upside down: no collective asked for
  // 95 deg tilted and turning up at 10 rad/s: the thrust axis reaches 90 deg within the
  // collective lead (10 rad/s x 20 ms = 11 deg), so |T_d| is asked for already.
  ASSERT_TRUE(g.plan(so3::exp(Vec3(95 * kDeg, 0, 0)), Vec3(-10.0, 0, 0), t, lo, hi, &out));
  EXPECT_TRUE(g.halfTurn());
  EXPECT_EQ(out.thrust[0], t.thrust_N);
  // Coasting through level: still the schedule (its input weight holds every rotor at f_max).
  ASSERT_TRUE(g.plan(so3::exp(Vec3(8 * kDeg, 0, 0)), Vec3(-3.0, 0, 0), t, lo, hi, &out));
  EXPECT_EQ(out.thrust[0], full);
  EXPECT_TRUE(g.halfTurn());
  // The coast is over: ordinary governing brakes the overshoot.
  ASSERT_TRUE(g.plan(so3::exp(Vec3(-32 * kDeg, 0, 0)), Vec3(-3.0, 0, 0), t, lo, hi, &out));
  EXPECT_FALSE(g.halfTurn());
  EXPECT_EQ(g.inputWeightFactor(), s.input_weight_factor);

  // Not for a node turning away from b3_d: 95 deg, turning further down at 10 rad/s (with the
  // long way off, which would go on round and so turn toward b3_d).
  {
    GovernorSettings back = s;
    back.long_way = false;
    ReferenceGovernor g2 = makeGovernor(back);
    ASSERT_TRUE(g2.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, lo, hi, &out));
    ASSERT_TRUE(g2.plan(so3::exp(Vec3(95 * kDeg, 0, 0)), Vec3(10.0, 0, 0), t, lo, hi, &out));
    ASSERT_TRUE(g2.halfTurn());
    EXPECT_EQ(out.thrust[0], 0.0);
  }
  // Without a coast (|T_d| at hover) it ends below the release angle.
  {
    ReferenceGovernor g3 = makeGovernor(s);
    ASSERT_TRUE(g3.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), hoverTarget(), lo, hi, &out));
    ASSERT_TRUE(g3.plan(so3::exp(Vec3(30 * kDeg, 0, 0)), Vec3(-4.0, 0, 0), hoverTarget(), lo, hi,
                        &out));
    EXPECT_TRUE(g3.halfTurn());
    ASSERT_TRUE(g3.plan(so3::exp(Vec3(8 * kDeg, 0, 0)), Vec3(-3.0, 0, 0), hoverTarget(), lo, hi,
                        &out));
    EXPECT_FALSE(g3.halfTurn());
  }
  // Not with a failed rotor (no range): the one-rotor pattern needs them all.
  {
    ReferenceGovernor g4 = makeGovernor(s);
    RotorVec hi_failed = hi;
    hi_failed(0) = lo(0);
    ASSERT_TRUE(g4.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, lo, hi_failed, &out));
    EXPECT_FALSE(g4.halfTurn());
  }
  // Without the schedule the same 95 deg node still points away and asks for nothing.
  GovernorSettings off = s;
  off.half_turn.enabled = false;
  ReferenceGovernor g_off = makeGovernor(off);
  ASSERT_TRUE(g_off.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, lo, hi, &out));
  EXPECT_FALSE(g_off.halfTurn());
  ASSERT_TRUE(g_off.plan(so3::exp(Vec3(95 * kDeg, 0, 0)), Vec3(-10.0, 0, 0), t, lo, hi, &out));
  EXPECT_EQ(out.thrust[0], 0.0);

  // Not from a fast start (a sweep case), nor from a tilt outside the band.
  g.reset();
  ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3(0, 1.5 * h.max_rate_rad_s, 0), t, lo, hi,
                     &out));
  EXPECT_FALSE(g.halfTurn());
  EXPECT_EQ(g.inputWeightFactor(), s.input_weight_factor);
  g.reset();
  ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI - h.tilt_band_rad - 0.05, 0, 0)), Vec3::Zero(), t, lo, hi,
                     &out));
  EXPECT_FALSE(g.halfTurn());
  // Nor about the diagonal (heading kept: the half-turn axis is (1, 1, 0)).
  g.reset();
  ASSERT_TRUE(g.plan(so3::exp(M_PI * Vec3(1, 1, 0).normalized()), Vec3::Zero(), t, lo, hi, &out));
  EXPECT_FALSE(g.halfTurn());
  // About pitch it is.
  g.reset();
  ASSERT_TRUE(g.plan(so3::exp(Vec3(0, M_PI, 0)), Vec3::Zero(), t, lo, hi, &out));
  EXPECT_TRUE(g.halfTurn());
  // The choice is made at the engagement: a slow start that speeds up keeps it.
  g.reset();
  ASSERT_TRUE(g.plan(so3::exp(Vec3(M_PI, 0, 0)), Vec3::Zero(), t, lo, hi, &out));
  ASSERT_TRUE(g.plan(so3::exp(Vec3(2.5, 0, 0)), Vec3(-8.0, 0, 0), t, lo, hi, &out));
  EXPECT_TRUE(g.halfTurn());

  for (auto [field, set] : std::initializer_list<std::pair<const char*, void (*)(HalfTurnSchedule&)>>{
           {"half_turn.tilt_band_rad", [](HalfTurnSchedule& x) { x.tilt_band_rad = 2.0; }},
           {"half_turn.max_rate_rad_s", [](HalfTurnSchedule& x) { x.max_rate_rad_s = -1.0; }},
           {"half_turn.axis_band_rad", [](HalfTurnSchedule& x) { x.axis_band_rad = 1.0; }},
           {"half_turn.acceleration_fraction",
            [](HalfTurnSchedule& x) { x.acceleration_fraction = 0.0; }},
           {"half_turn.deceleration_fraction",
            [](HalfTurnSchedule& x) { x.deceleration_fraction = 3.0; }},
           {"half_turn.boost_fraction", [](HalfTurnSchedule& x) { x.boost_fraction = NAN; }},
           {"half_turn.boost_band_rad", [](HalfTurnSchedule& x) { x.boost_band_rad = -0.1; }},
           {"half_turn.braking_lead_s", [](HalfTurnSchedule& x) { x.braking_lead_s = -1.0; }},
           {"half_turn.collective_lead_s", [](HalfTurnSchedule& x) { x.collective_lead_s = -1.0; }},
           {"half_turn.input_weight_factor",
            [](HalfTurnSchedule& x) { x.input_weight_factor = 0.0; }}}) {
    GovernorSettings bad;
    set(bad.half_turn);
    EXPECT_EQ(validate(bad).rfind(field, 0), 0u) << field << ": " << validate(bad);
  }
}

}  // namespace
