// Lee's geometric controller: equilibrium at hover, restoring signs on every axis, the
// moment law as published (with J-scaled gains), feed-forward, limits, bad input, rotor
// failure, and no heap use per update.
#include <gtest/gtest.h>

#include <cmath>

#include "so3nmpc/control/geometric_controller.hpp"
#include "so3nmpc/control/reference.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc {
namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

StateEstimate at(const Vec3& p, const Mat3& R = Mat3::Identity(), const Vec3& w = Vec3::Zero(),
                 const Vec3& v = Vec3::Zero()) {
  StateEstimate x;
  x.p_W = p;
  x.v_W = v;
  x.R_WB = R;
  x.omega_B = w;
  return x;
}

TEST(LeePosition, HoverIsAnEquilibrium) {
  LeePositionController pos(firefly(), {});
  const AttitudeTarget t = pos.update(at(Vec3(0, 0, 1)), hoverReference(Vec3(0, 0, 1), 0.4));
  EXPECT_NEAR(t.thrust_N, firefly().mass() * kGravity, 1e-12);
  EXPECT_LT((t.R_d - so3::exp(Vec3(0, 0, 0.4))).norm(), 1e-12);
  EXPECT_LT(t.omega_d.norm(), 1e-15);
}

TEST(LeePosition, ErrorsPushBackTowardsTheReference) {
  LeePositionController pos(firefly(), {});
  const FlatReference ref = hoverReference(Vec3(0, 0, 1));
  // Displaced +x: the thrust vector leans towards -x.
  EXPECT_LT(pos.update(at(Vec3(0.2, 0, 1)), ref).R_d(0, 2), -0.05);
  // Displaced -y: it leans towards +y.
  EXPECT_GT(pos.update(at(Vec3(0, -0.2, 1)), ref).R_d(1, 2), 0.05);
  // Too low: more thrust; too high: less.
  EXPECT_GT(pos.update(at(Vec3(0, 0, 0.8)), ref).thrust_N, firefly().mass() * kGravity + 1.0);
  EXPECT_LT(pos.update(at(Vec3(0, 0, 1.2)), ref).thrust_N, firefly().mass() * kGravity - 1.0);
  // Moving +y: lean towards -y to brake.
  EXPECT_LT(pos.update(at(Vec3(0, 0, 1), Mat3::Identity(), Vec3::Zero(), Vec3(0, 0.5, 0)), ref).R_d(1, 2),
            -0.05);
  // Exact PD law away from the limits: T = m (-k_x e_x - k_v e_v + g e3).
  const LeePositionGains g;
  const Vec3 e_x(0.05, -0.03, 0.02), e_v(0.1, 0.2, -0.1);
  const AttitudeTarget t = pos.update(at(Vec3(0, 0, 1) + e_x, Mat3::Identity(), Vec3::Zero(), e_v), ref);
  const Vec3 T = firefly().mass() * (-g.k_position_1_s2.cwiseProduct(e_x) -
                                     g.k_velocity_1_s.cwiseProduct(e_v) + kGravity * Vec3::UnitZ());
  EXPECT_NEAR(t.thrust_N, T.norm(), 1e-12);
  EXPECT_LT((t.R_d.col(2) - T.normalized()).norm(), 1e-12);
}

TEST(LeePosition, FeedForwardAccelerationAndJerk) {
  LeePositionController pos(firefly(), {});
  FlatReference ref = hoverReference(Vec3(0, 0, 1), 0.2);
  ref.a_W = Vec3(1.0, -0.5, 0.3);
  ref.j_W = Vec3(0.4, 0.7, -0.2);
  ref.yaw_rate_rad_s = 0.3;
  const AttitudeTarget t = pos.update(at(Vec3(0, 0, 1)), ref);
  const Vec3 T = firefly().mass() * (ref.a_W + kGravity * Vec3::UnitZ());
  EXPECT_NEAR(t.thrust_N, T.norm(), 1e-12);
  EXPECT_LT((t.R_d - so3::desiredAttitude(T, 0.2)).norm(), 1e-12);
  const Vec3 w = desiredBodyRate(T, firefly().mass() * ref.j_W, 0.2, 0.3);
  EXPECT_LT((t.omega_d - w).norm(), 1e-12);
  EXPECT_GT(t.omega_d.head<2>().norm(), 0.01);
}

TEST(LeePosition, TiltAndThrustAreLimited) {
  LeePositionGains g;
  g.max_tilt_rad = 0.5;
  LeePositionController pos(firefly(), g);
  const AttitudeTarget t = pos.update(at(Vec3(50, -80, 1)), hoverReference(Vec3(0, 0, 1)));
  EXPECT_NEAR(std::acos(t.R_d(2, 2)), 0.5, 1e-9);  // on the tilt limit, not beyond
  const AttitudeTarget up = pos.update(at(Vec3(0, 0, -100)), hoverReference(Vec3(0, 0, 1)));
  EXPECT_LE(up.thrust_N, 0.9 * 6 * 6.13 + 1e-9);
  // Falling-too-slow command (z far above): the vertical thrust keeps a floor.
  const AttitudeTarget down = pos.update(at(Vec3(0, 0, 100)), hoverReference(Vec3(0, 0, 1)));
  EXPECT_NEAR(down.thrust_N, 0.2 * firefly().mass() * kGravity, 1e-9);
}

TEST(LeeAttitude, MomentFollowsTheLeeLaw) {
  const LeeAttitudeGains g;
  LeeAttitudeController att(firefly(), g);
  const Mat3 J = firefly().inertia();
  // Small errors, so the wrench is inside what the rotors can deliver (yaw authority is small).
  const Mat3 R = so3::exp(Vec3(0.02, -0.01, 0.002));
  const Vec3 w(0.1, -0.05, 0.02);
  AttitudeTarget t;
  t.R_d = so3::exp(Vec3(-0.01, 0.02, 0.001));
  t.omega_d = Vec3(0.05, 0.1, -0.01);
  t.thrust_N = 15.0;
  const RotorCommand cmd = att.update(at(Vec3::Zero(), R, w), t);
  const Vec3 e_R = so3::attitudeError(R, t.R_d);
  const Vec3 e_w = so3::rateError(R, w, t.R_d, t.omega_d);
  const Vec3 M = -J * g.k_attitude_1_s2.cwiseProduct(e_R) - J * g.k_rate_1_s.cwiseProduct(e_w) +
                 w.cross(J * w) - J * so3::hat(w) * R.transpose() * t.R_d * t.omega_d;
  EXPECT_LT((att.lastMoment() - M).norm(), 1e-12);
  // The rotors deliver that wrench, with Lee's projected thrust f = |T_d| b3d . b3.
  const Vec4 wrench = firefly().wrench(cmd.thrust_N);
  EXPECT_NEAR(wrench(0), 15.0 * R.col(2).dot(t.R_d.col(2)), 1e-9);
  EXPECT_LT((wrench.tail<3>() - M).norm(), 1e-9);
  EXPECT_EQ(cmd.status, ControlStatus::kOk);
}

TEST(LeeAttitude, RestoringSignsOnEveryAxis) {
  LeeAttitudeController att(firefly(), {});
  AttitudeTarget level;
  level.thrust_N = firefly().mass() * kGravity;
  for (int axis = 0; axis < 3; ++axis) {
    // Rotated +0.1 rad about the axis: the moment about it is negative.
    att.update(at(Vec3::Zero(), so3::exp(0.1 * Vec3::Unit(axis))), level);
    EXPECT_LT(att.lastMoment()(axis), 0.0) << "axis " << axis;
    EXPECT_LT(att.lastMoment().norm() - std::abs(att.lastMoment()(axis)), 1e-9);
    // Turning +0.5 rad/s about it: braking moment.
    att.update(at(Vec3::Zero(), Mat3::Identity(), 0.5 * Vec3::Unit(axis)), level);
    EXPECT_LT(att.lastMoment()(axis), 0.0) << "axis " << axis;
  }
}

TEST(LeeAttitude, BadInputGivesABoundedSafeCommand) {
  LeeAttitudeController att(firefly(), {});
  AttitudeTarget t;
  t.thrust_N = 15.0;
  StateEstimate x = at(Vec3::Zero());
  x.omega_B.x() = std::nan("");
  RotorCommand cmd = att.update(x, t);
  EXPECT_EQ(cmd.status, ControlStatus::kInvalidInput);
  EXPECT_TRUE(cmd.thrust_N.allFinite());
  EXPECT_EQ(cmd.thrust_N.size(), 6);
  t.thrust_N = INFINITY;
  cmd = att.update(at(Vec3::Zero()), t);
  EXPECT_EQ(cmd.status, ControlStatus::kInvalidInput);
  EXPECT_TRUE(cmd.thrust_N.allFinite());
  // The position loop turns a NaN reference into a hover target.
  LeePositionController pos(firefly(), {});
  FlatReference ref;
  ref.p_W.x() = std::nan("");
  const AttitudeTarget safe = pos.update(at(Vec3::Zero()), ref);
  EXPECT_TRUE(safe.R_d.allFinite());
  EXPECT_NEAR(safe.thrust_N, firefly().mass() * kGravity, 1e-12);
}

TEST(Geometric, RotorFailureTurnsTheRotorOffAndFreesTheHeading) {
  auto c = makeGeometricController(firefly());
  EXPECT_EQ(c->name(), "geometric");
  const FlatReference ref = hoverReference(Vec3(0, 0, 1), 0.0);
  const StateEstimate yawed = at(Vec3(0, 0, 1), so3::exp(Vec3(0, 0, 0.7)));
  // Before: the yaw error is fought.
  RotorCommand cmd = c->update(yawed, ref);
  EXPECT_LT(std::abs(so3::heading(cmd.target.R_d)), 1e-12);
  c->notifyRotorFailure(3);
  cmd = c->update(yawed, ref);
  EXPECT_DOUBLE_EQ(cmd.thrust_N(3), 0.0);
  EXPECT_TRUE(cmd.target.free_heading);
  EXPECT_NEAR(so3::heading(cmd.target.R_d), 0.7, 1e-12);
  // Roll/pitch and thrust are still produced with five rotors.
  const Vec4 w = firefly().wrench(cmd.thrust_N);
  EXPECT_NEAR(w(0), firefly().mass() * kGravity, 1e-3);
  EXPECT_LT(w.segment<2>(1).norm(), 1e-3);
  // reset() restores the rotor (at hover all six share the thrust again).
  c->reset();
  EXPECT_NEAR(c->update(at(Vec3(0, 0, 1)), ref).thrust_N(3), firefly().hoverThrustPerRotor(), 1e-9);
}

TEST(Geometric, SettingsAreValidatedByName) {
  GeometricSettings s;
  s.attitude.k_rate_1_s.y() = -1.0;
  try {
    makeGeometricController(firefly(), s);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("k_rate_1_s"), std::string::npos);
  }
  GeometricSettings t;
  t.position.max_tilt_rad = 2.0;
  EXPECT_THROW(makeGeometricController(firefly(), t), std::invalid_argument);
}

TEST(Geometric, UpdateDoesNotAllocate) {
  auto c = makeGeometricController(firefly());
  FlatReference ref = hoverReference(Vec3(1, 0, 1), 0.3);
  ref.j_W = Vec3(0.1, 0.2, 0.0);
  const StateEstimate x = at(Vec3(0, 0.2, 0.9), so3::exp(Vec3(0.3, -0.2, 0.1)), Vec3(1, -1, 0.5));
  c->update(x, ref);
  testing::AllocationGuard guard;
  double sink = 0.0;
  for (int k = 0; k < 100; ++k) sink += c->update(x, ref).thrust_N.sum();
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_GT(sink, 0.0);
}

}  // namespace
}  // namespace so3nmpc
