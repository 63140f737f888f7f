// Reference trajectories: analytic derivatives against finite differences, the spiral's
// formula and heading, waypoint switching by the vehicle's distance, limits and continuity.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "so3nmpc/control/trajectories.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc {
namespace {

StateEstimate at(const Vec3& p, double yaw = 0.0) {
  StateEstimate x;
  x.p_W = p;
  x.R_WB = so3::exp(Vec3(0, 0, yaw));
  return x;
}

/// Central differences of p, v, a and yaw of a stateless sampler against v, a, j, yaw rate.
template <class Sampler>
void expectConsistentDerivatives(const Sampler& f, double t, double tol) {
  const double h = 1e-5;
  const FlatReference r = f(t), rp = f(t + h), rm = f(t - h);
  EXPECT_LT(((rp.p_W - rm.p_W) / (2 * h) - r.v_W).norm(), tol) << "v at t = " << t;
  EXPECT_LT(((rp.v_W - rm.v_W) / (2 * h) - r.a_W).norm(), tol) << "a at t = " << t;
  EXPECT_LT(((rp.a_W - rm.a_W) / (2 * h) - r.j_W).norm(), tol) << "j at t = " << t;
  EXPECT_NEAR(so3::wrapAngle(rp.yaw_rad - rm.yaw_rad) / (2 * h), r.yaw_rate_rad_s, tol)
      << "yaw rate at t = " << t;
}

TEST(Spiral, PaperFormulaAndHeading) {
  SpiralSettings s;
  s.offset_W = Vec3(0.5, -1.0, 3.0);
  const SpiralReference spiral(s);
  for (double t : {0.0, 1.0, 4.7, 13.3, 20.0}) {
    const FlatReference r = spiral.at(t);
    const Vec3 p = s.offset_W + Vec3(2 * std::cos(0.943 * t), 2 * std::sin(0.943 * t), 0.2 * t);
    EXPECT_LT((r.p_W - p).norm(), 1e-14);
    EXPECT_NEAR(r.yaw_rad, std::atan2(r.v_W.y(), r.v_W.x()), 1e-14);
    EXPECT_NEAR(r.yaw_rate_rad_s, 0.943, 1e-12);
    EXPECT_NEAR(r.v_W.norm(), std::hypot(2 * 0.943, 0.2), 1e-12);
  }
  EXPECT_LT((spiral.at(0.0).p_W - Vec3(2.5, -1.0, 3.0)).norm(), 1e-15);
  for (double t = 0.0; t <= 20.0; t += 0.61)
    expectConsistentDerivatives([&](double tt) { return spiral.at(tt); }, t, 1e-6);
  // sample() is the same as at(), whatever the vehicle does.
  SpiralReference s2(s);
  EXPECT_LT((s2.sample(3.0, at(Vec3(9, 9, 9))).p_W - spiral.at(3.0).p_W).norm(), 0.0 + 1e-15);
}

TEST(Spiral, ClockwiseAndStartTime) {
  SpiralSettings s;
  s.angular_rate_rad_s = -0.5;
  s.start_time_s = 2.0;
  const SpiralReference spiral(s);
  EXPECT_LT((spiral.at(2.0).p_W - (s.offset_W + Vec3(2, 0, 0))).norm(), 1e-15);
  EXPECT_NEAR(spiral.at(5.0).yaw_rate_rad_s, -0.5, 1e-12);
  for (double t = 2.0; t <= 10.0; t += 0.77)
    expectConsistentDerivatives([&](double tt) { return spiral.at(tt); }, t, 1e-6);
}

TEST(Spiral, RejectsBadSettings) {
  SpiralSettings s;
  s.radius_m = 0.0;
  EXPECT_THROW(SpiralReference{s}, std::invalid_argument);
  s = {};
  s.angular_rate_rad_s = 0.0;
  EXPECT_THROW(SpiralReference{s}, std::invalid_argument);
  s = {};
  s.offset_W.x() = std::nan("");
  EXPECT_THROW(SpiralReference{s}, std::invalid_argument);
}

TEST(Hold, ConstantWithZeroDerivatives) {
  HoldReference h(Vec3(1, 2, 3), 7.0);
  const FlatReference r = h.sample(5.0, at(Vec3::Zero()));
  EXPECT_EQ(r.p_W, Vec3(1, 2, 3));
  EXPECT_TRUE(r.v_W.isZero() && r.a_W.isZero() && r.j_W.isZero());
  EXPECT_NEAR(r.yaw_rad, so3::wrapAngle(7.0), 1e-15);
  EXPECT_EQ(r.yaw_rate_rad_s, 0.0);
  EXPECT_THROW(HoldReference(Vec3(0, std::nan(""), 0)), std::invalid_argument);
}

TEST(HeadingFromVelocity, UndefinedWhenSlow) {
  double yaw = 5.0, rate = 5.0;
  EXPECT_FALSE(headingFromVelocity(Vec3(0.01, 0, 1), Vec3::Zero(), 0.05, &yaw, &rate));
  EXPECT_EQ(yaw, 5.0);
  EXPECT_TRUE(headingFromVelocity(Vec3(0, -1, 0), Vec3(1, 0, 0), 0.05, &yaw, &rate));
  EXPECT_NEAR(yaw, -M_PI / 2, 1e-15);
  EXPECT_NEAR(rate, 1.0, 1e-15);  // v_x a_y - v_y a_x = 0 - (-1)(1)
}

TEST(Quintic, BoundaryConditionsAndDerivatives) {
  const Quintic q(1.0, 0.7, -2.0, 4.0, 2.5);
  double p, v, a, j;
  q.eval(0.0, &p, &v, &a, &j);
  EXPECT_NEAR(p, 1.0, 1e-14);
  EXPECT_NEAR(v, 0.7, 1e-14);
  EXPECT_NEAR(a, -2.0, 1e-14);
  q.eval(2.5 - 1e-12, &p, &v, &a, &j);
  EXPECT_NEAR(p, 4.0, 1e-10);
  EXPECT_NEAR(v, 0.0, 1e-10);
  EXPECT_NEAR(a, 0.0, 1e-9);
  q.eval(10.0, &p, &v, &a, &j);
  EXPECT_NEAR(p, 4.0, 1e-12);
  EXPECT_EQ(v, 0.0);
  for (double s = 0.1; s < 2.5; s += 0.3) {
    const double h = 1e-6;
    double pp, vp, ap, jp, pm, vm, am, jm;
    q.eval(s, &p, &v, &a, &j);
    q.eval(s + h, &pp, &vp, &ap, &jp);
    q.eval(s - h, &pm, &vm, &am, &jm);
    EXPECT_NEAR((pp - pm) / (2 * h), v, 1e-7);
    EXPECT_NEAR((vp - vm) / (2 * h), a, 1e-7);
    EXPECT_NEAR((ap - am) / (2 * h), j, 1e-6);
  }
}

std::vector<Vec3> squareCorners() {
  return {Vec3(2, 0, 1), Vec3(2, 2, 1), Vec3(0, 2, 1), Vec3(0, 0, 1)};
}

/// Flies a WaypointReference with a vehicle that follows the set-point with a lag, recording
/// what a test needs to check.
struct FollowerRun {
  std::vector<FlatReference> refs;
  std::vector<int> active;
  std::vector<double> t;
};

FollowerRun fly(WaypointReference& wp, Vec3 p, double duration_s, double lag_s = 0.3,
                double dt = 0.005) {
  FollowerRun run;
  for (double t = 0.0; t <= duration_s; t += dt) {
    const FlatReference r = wp.sample(t, at(p));
    run.refs.push_back(r);
    run.active.push_back(wp.activeCorner());
    run.t.push_back(t);
    p += (r.p_W - p) * (dt / lag_s);
  }
  return run;
}

TEST(Waypoints, VisitsCornersInOrderWithinLimits) {
  WaypointSettings s;
  s.corners_W = squareCorners();
  WaypointReference wp(s);
  const FollowerRun run = fly(wp, Vec3(0, 0, 1), 40.0);
  EXPECT_TRUE(wp.finished());
  EXPECT_EQ(wp.cornersReached(), 4);
  // Corner index only ever steps by one, through 0, 1, 2, 3.
  std::vector<int> order{run.active.front()};
  for (int a : run.active)
    if (a != order.back()) order.push_back(a);
  // The vehicle starts on corner 3 (the origin), which is not the active one: 0 comes first.
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2, 3}));
  double vmax = 0, amax = 0;
  for (std::size_t k = 1; k < run.refs.size(); ++k) {
    const FlatReference& r = run.refs[k];
    vmax = std::max(vmax, r.v_W.norm());
    amax = std::max(amax, r.a_W.norm());
    // Continuity across switches: no position, velocity or acceleration steps.
    const double dt = run.t[k] - run.t[k - 1];
    EXPECT_LT((r.p_W - run.refs[k - 1].p_W).norm(), s.max_speed_m_s * dt * 1.01 + 1e-12);
    EXPECT_LT((r.v_W - run.refs[k - 1].v_W).norm(), s.max_accel_m_s2 * dt * 1.01 + 1e-12);
  }
  EXPECT_LE(vmax, s.max_speed_m_s * (1 + 1e-6));
  EXPECT_LE(amax, s.max_accel_m_s2 * (1 + 1e-6));
  EXPECT_GT(vmax, 0.9 * s.max_speed_m_s);  // the limits are used, not just respected
  // Ends at the last corner.
  EXPECT_LT((run.refs.back().p_W - Vec3(0, 0, 1)).norm(), 1e-9);
}

TEST(Waypoints, HeadingAlongDirectionOfTravel) {
  WaypointSettings s;
  s.corners_W = squareCorners();
  WaypointReference wp(s);
  const FollowerRun run = fly(wp, Vec3(0, 0, 1), 40.0);
  int checked = 0;
  for (std::size_t k = 0; k < run.refs.size(); ++k) {
    const FlatReference& r = run.refs[k];
    double yaw, rate;
    // Mid-segment (fast, turn finished): heading equals the direction of travel.
    if (r.v_W.head<2>().norm() > 0.8 && std::abs(r.yaw_rate_rad_s) < 1e-9 &&
        headingFromVelocity(r.v_W, r.a_W, 0.1, &yaw, &rate)) {
      EXPECT_NEAR(so3::wrapAngle(r.yaw_rad - yaw), 0.0, 1e-9) << "t = " << run.t[k];
      ++checked;
    }
    EXPECT_LE(std::abs(r.yaw_rate_rad_s), s.max_yaw_rate_rad_s * (1 + 1e-6));
  }
  EXPECT_GT(checked, 100);
  // The last leg heads -90 deg; the turn aims from where the set-point was when the vehicle
  // got inside the radius (not quite on the corner yet), hence the small offset allowed.
  EXPECT_NEAR(run.refs[run.refs.size() - 1].yaw_rad, -M_PI / 2, 0.05);
}

TEST(Waypoints, SwitchesOnlyWhenTheVehicleIsClose) {
  WaypointSettings s;
  s.corners_W = squareCorners();
  WaypointReference wp(s);
  // The vehicle never moves: the set-point reaches corner 0 and waits there.
  for (double t = 0.0; t < 20.0; t += 0.01) wp.sample(t, at(Vec3(0, 0, 1)));
  EXPECT_EQ(wp.activeCorner(), 0);
  EXPECT_EQ(wp.cornersReached(), 0);
  EXPECT_LT((wp.sample(20.0, at(Vec3(0, 0, 1))).p_W - Vec3(2, 0, 1)).norm(), 1e-9);
  // Just outside the radius: still not; just inside: switch.
  wp.sample(20.01, at(Vec3(2.0 - 0.201, 0, 1)));
  EXPECT_EQ(wp.activeCorner(), 0);
  wp.sample(20.02, at(Vec3(2.0 - 0.199, 0, 1)));
  EXPECT_EQ(wp.activeCorner(), 1);
  // A NaN estimate never switches.
  const FlatReference r = wp.sample(20.03, at(Vec3(std::nan(""), 0, 0)));
  EXPECT_EQ(wp.activeCorner(), 1);
  EXPECT_TRUE(r.p_W.allFinite());
}

TEST(Waypoints, StartInsideFirstCornerAndLoop) {
  WaypointSettings s;
  s.corners_W = squareCorners();
  s.loop = true;
  s.acceptance_radius_m = 0.3;
  WaypointReference wp(s);
  wp.sample(0.0, at(Vec3(2.1, 0.1, 1.0)));
  EXPECT_EQ(wp.activeCorner(), 1);  // started inside corner 0's radius
  fly(wp, Vec3(2.1, 0.1, 1.0), 60.0);
  EXPECT_FALSE(wp.finished());
  EXPECT_GT(wp.cornersReached(), 5);  // went round more than once
  wp.reset();
  EXPECT_EQ(wp.cornersReached(), 0);
  EXPECT_EQ(wp.activeCorner(), 0);
}

TEST(Waypoints, SegmentDerivativesAreConsistent) {
  WaypointSettings s;
  s.corners_W = {Vec3(3, -1, 2), Vec3(-1, 2, 0.5)};
  WaypointReference wp(s);
  const StateEstimate far = at(Vec3(0, 0, 0), 0.4);
  wp.sample(0.0, far);  // plans the first segment from the origin
  // Between switches the reference is a function of t only: probe it with the vehicle far away.
  for (double t = 0.05; t < 6.0; t += 0.23) {
    expectConsistentDerivatives([&](double tt) { return wp.sample(tt, far); }, t, 1e-5);
  }
  // Starts at the vehicle, heading turns from the vehicle's heading.
  WaypointReference wp2(s);
  const FlatReference r0 = wp2.sample(0.0, far);
  EXPECT_LT(r0.p_W.norm(), 1e-12);
  EXPECT_NEAR(r0.yaw_rad, 0.4, 1e-12);
}

TEST(Waypoints, RejectsBadSettings) {
  WaypointSettings s;
  EXPECT_THROW(WaypointReference{s}, std::invalid_argument);  // no corners
  s.corners_W = squareCorners();
  s.acceptance_radius_m = 0.0;
  EXPECT_THROW(WaypointReference{s}, std::invalid_argument);
  s.acceptance_radius_m = 0.2;
  s.max_speed_m_s = -1.0;
  EXPECT_THROW(WaypointReference{s}, std::invalid_argument);
  s.max_speed_m_s = 1.0;
  s.corners_W[2].z() = std::nan("");
  try {
    WaypointReference wp(s);
    ADD_FAILURE() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("corners_W[2]"), std::string::npos) << e.what();
  }
}

TEST(References, SampleIsAllocationFree) {
  SpiralReference spiral;
  HoldReference hold(Vec3(0, 0, 1));
  WaypointSettings s;
  s.corners_W = squareCorners();
  WaypointReference wp(s);
  Vec3 p(0, 0, 1);
  double sink = 0.0;
  testing::AllocationGuard guard;
  for (int k = 0; k < 4000; ++k) {
    const double t = 0.005 * k;
    const FlatReference r = wp.sample(t, at(p));  // includes the switches
    p += (r.p_W - p) * 0.02;
    sink += r.p_W.x() + spiral.sample(t, at(p)).p_W.x() + hold.sample(t, at(p)).p_W.x();
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GT(wp.cornersReached(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace so3nmpc
