// The LQR position loop: gains, signs, feed-forward, limits, anti-windup, integral action,
// flatness feed-forward, rotor-failure mode, bad input and allocation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "so3nmpc/control/flatness.hpp"
#include "so3nmpc/control/position_lqr.hpp"
#include "so3nmpc/control/rotor_drag.hpp"
#include "so3nmpc/control/trajectories.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc {
namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}
double weight() { return firefly().mass() * kGravity; }

StateEstimate state(double t, const Vec3& p, const Vec3& v = Vec3::Zero(), double yaw = 0.0) {
  StateEstimate x;
  x.t_s = t;
  x.p_W = p;
  x.v_W = v;
  x.R_WB = so3::exp(Vec3(0, 0, yaw));
  return x;
}

TEST(PositionLqr, DefaultGainsFromTheRiccatiSolve) {
  PositionLqrController c(firefly());
  const Mat3& K = c.gains();
  // The integral gain of a chain of integrators is sqrt(q_int / r) (the (1,1) Riccati entry).
  EXPECT_NEAR(K(0, 0), std::sqrt(4.0 / 1.0), 1e-9);
  EXPECT_NEAR(K(2, 0), std::sqrt(9.0 / 1.0), 1e-9);
  EXPECT_EQ(K.row(0), K.row(1));
  EXPECT_LT((K.row(0) - axisLqrGain(PositionLqrSettings{}.xy)).norm(), 1e-15);
  // Values quoted in the header, the config and the docs.
  EXPECT_NEAR(K(0, 1), 8.32, 0.005);
  EXPECT_NEAR(K(0, 2), 5.06, 0.005);
  EXPECT_NEAR(K(2, 1), 11.91, 0.005);
  EXPECT_NEAR(K(2, 2), 6.99, 0.005);
  // Closed loop s^3 + K_v s^2 + K_p s + K_i is Hurwitz (Routh: K_v K_p > K_i).
  for (int k = 0; k < 3; ++k) EXPECT_GT(K(k, 2) * K(k, 1), K(k, 0));
}

TEST(PositionLqr, HoverOnReferenceIsLevelHoverThrust) {
  PositionLqrController c(firefly());
  const FlatReference ref = hoverReference(Vec3(1, 2, 3), 0.7);
  const AttitudeTarget t = c.update(state(0.0, Vec3(1, 2, 3), Vec3::Zero(), 0.7), ref);
  EXPECT_NEAR(t.thrust_N, weight(), 1e-12);
  EXPECT_LT((t.R_d - so3::exp(Vec3(0, 0, 0.7))).norm(), 1e-12);
  EXPECT_LT(t.omega_d.norm(), 1e-15);
  EXPECT_FALSE(t.free_heading);
}

TEST(PositionLqr, ErrorSignsAndFeedForward) {
  PositionLqrController c(firefly());
  const Mat3& K = c.gains();
  FlatReference ref = hoverReference(Vec3::Zero());
  // Vehicle 0.1 m to +x, moving +y at 0.2 m/s, 0.05 m low.
  AttitudeTarget t = c.update(state(0.0, Vec3(0.1, 0.0, -0.05), Vec3(0, 0.2, 0)), ref);
  const Vec3 a = c.lastAcceleration();
  EXPECT_NEAR(a.x(), -K(0, 1) * 0.1, 1e-12);
  EXPECT_NEAR(a.y(), -K(1, 2) * 0.2, 1e-12);
  EXPECT_NEAR(a.z(), K(2, 1) * 0.05, 1e-12);
  // The thrust axis leans back toward the reference (-x) and against the drift (-y).
  EXPECT_LT(t.R_d.col(2).x(), 0.0);
  EXPECT_LT(t.R_d.col(2).y(), 0.0);
  EXPECT_NEAR(t.thrust_N, (firefly().mass() * (a + kGravity * Vec3::UnitZ())).norm(), 1e-9);
  // On the reference, T_d = m (a_ref + g e3) exactly.
  c.reset();
  ref.a_W = Vec3(1.0, -0.5, 0.3);
  t = c.update(state(0.0, Vec3::Zero()), ref);
  const Vec3 T = firefly().mass() * (ref.a_W + kGravity * Vec3::UnitZ());
  EXPECT_LT((t.R_d.col(2) - T.normalized()).norm(), 1e-12);
  EXPECT_NEAR(t.thrust_N, T.norm(), 1e-12);
}

TEST(PositionLqr, FlatnessFeedForwardAlongTheSpiral) {
  PositionLqrSettings no_drag;
  no_drag.rotor_drag_feedforward = false;
  PositionLqrController c(firefly(), no_drag);
  const SpiralReference spiral;
  for (double t = 0.0; t < 10.0; t += 0.5) {
    const FlatReference r = spiral.at(t);
    StateEstimate x = state(t, r.p_W, r.v_W);
    const AttitudeTarget target = c.update(x, r);
    const FlatAttitude fa =
        flatAttitudeFromAcceleration(firefly().mass(), r.a_W, r.j_W, r.yaw_rad, r.yaw_rate_rad_s);
    EXPECT_LT((target.R_d - fa.R_d).norm(), 1e-12);
    EXPECT_LT((target.omega_d - fa.omega_d).norm(), 1e-12);
    EXPECT_GT(target.omega_d.head<2>().norm(), 0.1);
  }
}

TEST(PositionLqr, TiltAndThrustLimits) {
  PositionLqrSettings s;
  s.max_tilt_rad = 30.0 * M_PI / 180.0;
  PositionLqrController c(firefly(), s);
  const ThrustEnvelope& env = c.envelope();
  EXPECT_NEAR(env.max_thrust_N, 6 * 6.13 * (1.0 - s.thrust_margin), 1e-12);
  EXPECT_NEAR(env.min_thrust_N, 0.25 * weight(), 1e-12);
  FlatReference ref = hoverReference(Vec3::Zero());
  // A large horizontal demand: tilt is capped, the vertical thrust still carries the weight.
  ref.a_W = Vec3(30.0, 10.0, 0.0);
  AttitudeTarget t = c.update(state(0.0, Vec3::Zero()), ref);
  const Vec3 b3 = t.R_d.col(2);
  EXPECT_NEAR(std::acos(b3.z()), s.max_tilt_rad, 1e-12);
  EXPECT_NEAR(t.thrust_N * b3.z(), weight(), 1e-9);
  EXPECT_NEAR(std::atan2(b3.y(), b3.x()), std::atan2(10.0, 30.0), 1e-12);  // direction kept
  EXPECT_TRUE(c.horizontalSaturated());
  EXPECT_FALSE(c.verticalSaturated());
  // Straight up, far beyond the rotors: |T| = max.
  c.reset();
  ref.a_W = Vec3(0, 0, 50);
  t = c.update(state(0.0, Vec3::Zero()), ref);
  EXPECT_NEAR(t.thrust_N, env.max_thrust_N, 1e-12);
  EXPECT_TRUE(c.verticalSaturated());
  // Falling faster than gravity allows: vertical thrust at its floor, still upright.
  c.reset();
  ref.a_W = Vec3(0, 0, -20);
  t = c.update(state(0.0, Vec3::Zero()), ref);
  EXPECT_NEAR(t.thrust_N, env.min_thrust_N, 1e-12);
  EXPECT_GT(t.R_d(2, 2), 0.999);
  // Near the thrust ceiling the norm limit takes horizontal thrust first.
  c.reset();
  ref.a_W = Vec3(12.0, 0, 10.0);
  t = c.update(state(0.0, Vec3::Zero()), ref);
  EXPECT_NEAR(t.thrust_N, env.max_thrust_N, 1e-9);
  EXPECT_NEAR(t.thrust_N * t.R_d(2, 2), firefly().mass() * (10.0 + kGravity), 1e-9);
}

TEST(ThrustEnvelope, ViolationNamesTheLimit) {
  PositionLqrController c(firefly());
  const ThrustEnvelope& env = c.envelope();
  EXPECT_EQ(env.violation(Vec3(1, 1, 0)), "");
  EXPECT_NE(env.violation(Vec3(0, 0, 20)).find("above the limit"), std::string::npos);
  EXPECT_NE(env.violation(Vec3(12, 0, 0)).find("tilt"), std::string::npos);
  EXPECT_NE(env.violation(Vec3(0, 0, -9)).find("below the minimum"), std::string::npos);
}

/// Closed loop on the per-axis double integrator the controller assumes, with an acceleration
/// disturbance: p_ddot = a_cmd + d.
struct PointMass {
  Vec3 p = Vec3::Zero(), v = Vec3::Zero();
  void step(const Vec3& a, double dt) {
    v += a * dt;
    p += v * dt;
  }
};

TEST(PositionLqr, IntegralRemovesConstantDisturbance) {
  PositionLqrController c(firefly());
  PointMass m;
  m.p = Vec3(0, 0, 1);
  const Vec3 d(0.3, -0.2, -0.8);  // e.g. wind and a 8 % heavier vehicle
  const FlatReference ref = hoverReference(Vec3(0, 0, 1));
  const double dt = 0.01;
  for (int k = 0; k < 6000; ++k) {
    c.update(state(k * dt, m.p, m.v), ref);
    m.step(c.lastAcceleration() + d, dt);
  }
  EXPECT_LT((m.p - Vec3(0, 0, 1)).norm(), 2e-3);
  // At rest a_cmd = -d, i.e. K_int * integral = d.
  const Vec3 Ki = c.gains().col(0);
  EXPECT_LT((Ki.cwiseProduct(c.integral()) - d).norm(), 5e-3);
}

/// Overshoot of an 8 m step in x under a 20 deg tilt limit, and whether the integral stayed
/// frozen on every step after a saturated one.
double stepOvershoot(const PositionLqrSettings& s, int* saturated_steps, bool* froze,
                     double* final_error) {
  PositionLqrController c(firefly(), s);
  PointMass m;
  const FlatReference ref = hoverReference(Vec3(8, 0, 0));
  const double dt = 0.01;
  double overshoot = 0.0;
  *saturated_steps = 0;
  *froze = true;
  for (int k = 0; k < 3000; ++k) {
    const Vec3 before = c.integral();
    const bool was_saturated = c.horizontalSaturated();
    c.update(state(k * dt, m.p, m.v), ref);
    if (was_saturated) {
      ++*saturated_steps;
      *froze = *froze && c.integral().x() == before.x();
    }
    m.step(c.lastAcceleration(), dt);
    overshoot = std::max(overshoot, m.p.x() - 8.0);
  }
  *final_error = std::abs(m.p.x() - 8.0);
  return overshoot;
}

TEST(PositionLqr, AntiWindupFreezesAndClampsTheIntegral) {
  PositionLqrSettings s;
  s.max_tilt_rad = 20.0 * M_PI / 180.0;
  // The envelope's limits are what is tested here: the far-error bounds off.
  s.max_feedback_tilt_rad = M_PI / 2;
  s.max_position_error_m = std::numeric_limits<double>::infinity();
  int saturated = 0;
  bool froze = false;
  double final_error = 0.0;
  const double with_integral = stepOvershoot(s, &saturated, &froze, &final_error);
  EXPECT_GT(saturated, 50);
  EXPECT_TRUE(froze);
  EXPECT_LT(final_error, 1e-2);
  // Reference: the same gains with the integral never charging. The saturated PD part
  // overshoots by itself (braking is tilt-limited too); the integral must add little to that.
  PositionLqrSettings no_int = s;
  no_int.integral_band_m = 1e-12;
  const double without_integral = stepOvershoot(no_int, &saturated, &froze, &final_error);
  EXPECT_LT(with_integral, without_integral + 0.05)
      << "with integral " << with_integral << " m, without " << without_integral << " m";
  // Clamp: a persistent error that is never saturated still cannot grow the integral's share
  // beyond max_integral_accel.
  PositionLqrController c2(firefly());
  for (int k = 0; k < 2000; ++k) c2.update(state(k * 0.01, Vec3(0.3, 0, 0)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(c2.gains()(0, 0) * std::abs(c2.integral().x()), 2.0, 1e-12);
  // Nor is an error outside the band.
  PositionLqrController c4(firefly());
  for (int k = 0; k < 100; ++k) c4.update(state(k * 0.01, Vec3(0.6, 0, 0.4)), hoverReference(Vec3::Zero()));
  EXPECT_EQ(c4.integral().x(), 0.0);
  EXPECT_NEAR(c4.integral().z(), 0.4 * 0.99, 1e-12);
  // Gaps are not integrated.
  PositionLqrController c3(firefly());
  c3.update(state(0.0, Vec3(0.3, 0, 0)), hoverReference(Vec3::Zero()));
  c3.update(state(5.0, Vec3(0.3, 0, 0)), hoverReference(Vec3::Zero()));
  EXPECT_EQ(c3.integral().x(), 0.0);
}

TEST(PositionLqr, RotorFailureFreesHeadingAndLowersThrustLimit) {
  PositionLqrController c(firefly());
  FlatReference ref = hoverReference(Vec3(0, 0, 2), 1.0);
  ref.yaw_rate_rad_s = 0.5;
  c.notifyRotorFailure(0);
  EXPECT_TRUE(c.headingFree());
  EXPECT_NEAR(c.envelope().max_thrust_N, 4 * 6.13 * (1.0 - PositionLqrSettings{}.thrust_margin), 1e-12);
  // The vehicle spins at heading -1.0: R_d follows it, not the reference's 1.0.
  StateEstimate x = state(0.0, Vec3(0.2, 0, 2), Vec3::Zero(), -1.0);
  x.omega_B = Vec3(0, 0, 3.0);
  const AttitudeTarget t = c.update(x, ref);
  EXPECT_TRUE(t.free_heading);
  // desiredAttitude puts b2d normal to the heading vector [cos psi, sin psi, 0].
  auto headingOf = [](const Mat3& R_d, double psi) {
    return R_d.col(1).dot(Vec3(std::cos(psi), std::sin(psi), 0.0));
  };
  EXPECT_NEAR(headingOf(t.R_d, -1.0), 0.0, 1e-12);
  EXPECT_GT(std::abs(headingOf(t.R_d, 1.0)), 0.5);
  EXPECT_NEAR(t.omega_d.z(), 0.0, 1e-12);
  // Position still held: leans back toward -x.
  EXPECT_LT(t.R_d.col(2).x(), 0.0);
  c.reset();
  EXPECT_FALSE(c.headingFree());
  EXPECT_NEAR(c.envelope().max_thrust_N, 6 * 6.13 * (1.0 - PositionLqrSettings{}.thrust_margin), 1e-12);
  EXPECT_NEAR(headingOf(c.update(x, ref).R_d, 1.0), 0.0, 1e-12);
  c.notifyRotorFailure(17);  // not a rotor: ignored
  EXPECT_FALSE(c.headingFree());
}

TEST(PositionLqr, OmegaFeedForwardIsBoundedByGyroRange) {
  PositionLqrController c(firefly());
  FlatReference ref = hoverReference(Vec3::Zero());
  ref.j_W = Vec3(1e5, 0, 0);
  const AttitudeTarget t = c.update(state(0.0, Vec3::Zero()), ref);
  EXPECT_NEAR(t.omega_d.y(), firefly().params().omega_max_rad_s.y(), 1e-12);
}

TEST(PositionLqr, NonFiniteInputGivesSafeTarget) {
  PositionLqrController c(firefly());
  c.update(state(0.0, Vec3(0.1, 0, 0)), hoverReference(Vec3::Zero()));
  c.update(state(0.01, Vec3(0.1, 0, 0)), hoverReference(Vec3::Zero()));
  const Vec3 integral = c.integral();
  StateEstimate bad = state(0.02, Vec3(std::nan(""), 0, 0), Vec3::Zero(), 0.4);
  AttitudeTarget t = c.update(bad, hoverReference(Vec3::Zero()));
  EXPECT_TRUE(so3::isRotation(t.R_d));
  EXPECT_NEAR(t.R_d(2, 2), 1.0, 1e-12);
  EXPECT_NEAR(so3::heading(t.R_d), 0.4, 1e-12);
  EXPECT_NEAR(t.thrust_N, weight(), 1e-12);
  EXPECT_TRUE(t.omega_d.allFinite());
  FlatReference bad_ref = hoverReference(Vec3::Zero());
  bad_ref.j_W.z() = INFINITY;
  t = c.update(state(0.03, Vec3::Zero()), bad_ref);
  EXPECT_NEAR(t.thrust_N, weight(), 1e-12);
  EXPECT_EQ(c.integral(), integral);
}

TEST(PositionLqr, RejectsBadSettings) {
  auto expectError = [](PositionLqrSettings s, const std::string& fragment) {
    try {
      PositionLqrController c(firefly(), s);
      ADD_FAILURE() << "expected std::invalid_argument with '" << fragment << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  PositionLqrSettings s;
  s.xy.q_int = 0.0;
  expectError(s, "xy.q_int");
  s = {};
  s.z.r = -1.0;
  expectError(s, "z.r");
  s = {};
  s.max_tilt_rad = 2.0;
  expectError(s, "max_tilt_rad");
  s = {};
  s.thrust_margin = 0.7;  // 6 x 6.13 x 0.3 = 11 N < 15.1 N weight
  expectError(s, "not more than the weight");
  s = {};
  s.min_thrust_fraction = 1.5;
  expectError(s, "min_thrust_fraction");
}

TEST(PositionLqr, UpdateIsAllocationFree) {
  PositionLqrController c(firefly());
  const SpiralReference spiral;
  double sink = 0.0;
  testing::AllocationGuard guard;
  for (int k = 0; k < 1000; ++k) {
    const FlatReference r = spiral.at(0.01 * k);
    sink += c.update(state(0.01 * k, r.p_W + Vec3(0.1, 0, 0), r.v_W), r).thrust_N;
    if (k == 500) c.notifyRotorFailure(2);
  }
  // The shaped way back too: engaged 4 m off, re-seeded by a jump, dropped while the inner loop
  // flies its own path, engaged again when it hands back.
  c.reset();
  for (int k = 0; k < 600; ++k) {
    const Vec3 p = k < 300 ? Vec3(4.0, 0, 1) : Vec3(-3.0, 2.0, 1);
    c.innerLoopFollowed(!(k >= 400 && k < 450));
    sink += c.update(state(0.005 * k, p), hoverReference(Vec3(0, 0, 1))).thrust_N;
  }
  EXPECT_TRUE(c.returning());
  c.reset();
  EXPECT_FALSE(c.returning());
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace so3nmpc

namespace so3nmpc {
namespace {

// Far from the reference the loop flies back instead of leaping: the error it sees is clipped to
// max_position_error_m and the horizontal PD feedback tilts the thrust by at most
// max_feedback_tilt; close to the reference it is the plain linear law.
TEST(PositionLqr, FarFromTheReferenceTheFeedbackIsBounded) {
  PositionLqrSettings s;
  s.return_jerk_m_s3 = 0.0;  // the unshaped laws (the shaped way back is tested below)
  const Eigen::Matrix3d K = PositionLqrController(firefly(), s).gains();
  // 5 m sideways at rest: the tilt the feedback asks for is the bound, pointing back.
  PositionLqrController c(firefly(), s);
  AttitudeTarget t = c.update(state(0.0, Vec3(5.0, 0, 0)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(std::acos(t.R_d(2, 2)), s.max_feedback_tilt_rad, 1e-9);
  EXPECT_LT(t.R_d.col(2).x(), 0.0);
  // 3 m below at rest: the vertical command is K_pos x 1 m, not K_pos x 3 m.
  c.reset();
  c.update(state(0.0, Vec3(0, 0, -3.0)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(c.lastAcceleration().z(), K(2, 1) * s.max_position_error_m, 1e-9);
  // Without the cruise, flying back at K_pos / K_vel x 1 m: no horizontal acceleration.
  PositionLqrSettings plain = s;
  plain.return_speed_m_s = 0.0;
  PositionLqrController cp(firefly(), plain);
  const double v_back = K(0, 1) / K(0, 2) * s.max_position_error_m;
  cp.update(state(0.0, Vec3(5.0, 0, 0), Vec3(-v_back, 0, 0)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(cp.lastAcceleration().x(), 0.0, 1e-9);
  // Close by, the linear law: a_x = -(K_int xi + K_pos e + K_vel v) on the first step (xi = 0).
  c.reset();
  c.update(state(0.0, Vec3(0.1, 0, 0), Vec3(0.05, 0, 0)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(c.lastAcceleration().x(), -(K(0, 1) * 0.1 + K(0, 2) * 0.05), 1e-9);
  // The reference's own acceleration is not bounded by it (a spiral needs 10 deg).
  c.reset();
  FlatReference ref = hoverReference(Vec3::Zero());
  ref.a_W = Vec3(3.0, 0, 0);
  t = c.update(state(0.0, Vec3::Zero()), ref);
  EXPECT_NEAR(std::atan2(t.R_d(0, 2), t.R_d(2, 2)), std::atan2(3.0, kGravity), 1e-9);
}

}  // namespace
}  // namespace so3nmpc

namespace so3nmpc {
namespace {

// With rotor_drag_feedforward the thrust vector also carries the rotor drag of the reference
// velocity in the rotor plane: T_d = m (a_ref + (c/m) v_ref,perp + g e3) on the reference.
TEST(PositionLqr, RotorDragOfTheReferenceVelocityIsFedForward) {
  const double k = linearRotorDragPerMass(firefly());
  // n c w_hover / m for the Firefly: 6 x 8.06428e-5 x sqrt(m g / 6 / 6.7e-6) / 1.54.
  EXPECT_NEAR(k, 6 * 8.06428e-5 * std::sqrt(weight() / 6 / 6.7e-6) / firefly().mass(), 1e-12);
  EXPECT_GT(k, 0.1);
  PositionLqrController c(firefly());
  FlatReference ref = hoverReference(Vec3::Zero());
  ref.v_W = Vec3(2.0, 0.0, 0.5);  // level attitude: only the horizontal part drags
  const AttitudeTarget t = c.update(state(0.0, Vec3::Zero(), ref.v_W), ref);
  const Vec3 T_expected = firefly().mass() * (Vec3(k * 2.0, 0.0, 0.0) + kGravity * Vec3::UnitZ());
  EXPECT_NEAR(t.thrust_N, T_expected.norm(), 1e-9);
  EXPECT_LT((t.R_d.col(2) - T_expected.normalized()).norm(), 1e-12);
  // Off: no drag term.
  PositionLqrSettings off;
  off.rotor_drag_feedforward = false;
  PositionLqrController d(firefly(), off);
  EXPECT_NEAR(d.update(state(0.0, Vec3::Zero(), ref.v_W), ref).thrust_N, weight(), 1e-9);
}

}  // namespace
}  // namespace so3nmpc

namespace so3nmpc {
namespace {

// While the horizontal position error is clipped (far from the reference) neither horizontal axis
// integrates: an x error inside the integral band while the vehicle is still 3 m off in y would
// otherwise charge the x integral and throw the vehicle past the reference once it is back. The
// vertical axis, not clipped, integrates; near the reference x charges as before.
TEST(PositionLqr, NoHorizontalAxisIntegratesWhileTheErrorIsClipped) {
  PositionLqrController c(firefly());
  for (int k = 0; k < 400; ++k) {
    c.update(state(k * 0.005, Vec3(0.3, 3.0, 0.2)), hoverReference(Vec3::Zero()));
  }
  EXPECT_EQ(c.integral().x(), 0.0);
  EXPECT_NEAR(c.integral().z(), 0.2 * 399 * 0.005, 1e-9);
  for (int k = 400; k < 600; ++k) {
    c.update(state(k * 0.005, Vec3(0.3, 0.2, 0.2)), hoverReference(Vec3::Zero()));
  }
  EXPECT_NEAR(c.integral().x(), 0.3 * 199 * 0.005, 1e-9);  // the first step back is still frozen
}

}  // namespace
}  // namespace so3nmpc

namespace so3nmpc {
namespace {

// While the attitude loop reports that it did not fly this loop's target (the NMPC's governor is
// flying a recovery path), nothing integrates; once it follows again, integration resumes (the
// horizontal axes once the shaped way back from where the recovery left the vehicle is done).
TEST(PositionLqr, NothingIntegratesWhileTheInnerLoopFliesItsOwnPath) {
  PositionLqrController c(firefly());
  c.innerLoopFollowed(false);
  for (int k = 0; k < 100; ++k) c.update(state(k * 0.005, Vec3(0.3, 0.1, 0.2)), hoverReference(Vec3::Zero()));
  EXPECT_EQ(c.integral(), Vec3::Zero());
  c.innerLoopFollowed(true);
  for (int k = 100; k < 200; ++k) c.update(state(k * 0.005, Vec3(0.3, 0.1, 0.2)), hoverReference(Vec3::Zero()));
  // Handed back 0.32 m off, the horizontal way back is shaped (and not integrated); the
  // vertical axis integrates at once.
  EXPECT_TRUE(c.returning());
  EXPECT_EQ(c.integral().x(), 0.0);
  EXPECT_NEAR(c.integral().z(), 0.2 * 100 * 0.005, 1e-9);
  // Without the shaped way back, both integrate as soon as the inner loop follows again.
  PositionLqrSettings unshaped;
  unshaped.return_jerk_m_s3 = 0.0;
  PositionLqrController u(firefly(), unshaped);
  u.innerLoopFollowed(false);
  for (int k = 0; k < 100; ++k) u.update(state(k * 0.005, Vec3(0.3, 0.1, 0.2)), hoverReference(Vec3::Zero()));
  u.innerLoopFollowed(true);
  for (int k = 100; k < 200; ++k) u.update(state(k * 0.005, Vec3(0.3, 0.1, 0.2)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(u.integral().x(), 0.3 * 100 * 0.005, 1e-9);
  c.innerLoopFollowed(false);
  c.reset();  // reset forgets the flag
  c.update(state(1.0, Vec3(0.3, 0, 0)), hoverReference(Vec3::Zero()));
  c.update(state(1.005, Vec3(0.3, 0, 0)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(c.integral().x(), 0.3 * 0.005, 1e-12);
}

}  // namespace
}  // namespace so3nmpc

namespace so3nmpc {
namespace {

// Braking a horizontal speed above the return speed may tilt up to max_braking_tilt (fully at
// twice the return speed); at the return speed the feedback tilt bound holds; with the braking
// tilt equal to the feedback tilt, the feedback tilt at any speed.
TEST(PositionLqr, FastVehiclesBrakeWithTheBrakingTilt) {
  const PositionLqrSettings s;
  const Eigen::Matrix3d K = PositionLqrController(firefly(), s).gains();
  const double v_back = K(0, 1) / K(0, 2) * s.max_position_error_m;
  const auto tilt = [&](const PositionLqrSettings& st, double speed) {
    PositionLqrController c(firefly(), st);
    const AttitudeTarget t = c.update(state(0.0, Vec3::Zero(), Vec3(speed, 0, 0)),
                                      hoverReference(Vec3::Zero()));
    EXPECT_LT(t.R_d.col(2).x(), 0.0);  // braking: thrust tilted against the motion
    return std::acos(t.R_d(2, 2));
  };
  EXPECT_NEAR(tilt(s, 5.0), s.max_braking_tilt_rad, 1e-9);
  EXPECT_NEAR(tilt(s, 2.5 * v_back), s.max_braking_tilt_rad, 1e-9);
  EXPECT_NEAR(tilt(s, v_back), s.max_feedback_tilt_rad, 1e-9);
  const double mid = tilt(s, 1.5 * v_back);
  EXPECT_GT(mid, s.max_feedback_tilt_rad + 0.05);
  EXPECT_LT(mid, s.max_braking_tilt_rad - 0.05);
  PositionLqrSettings off = s;
  off.max_braking_tilt_rad = s.max_feedback_tilt_rad;
  EXPECT_NEAR(tilt(off, 5.0), s.max_feedback_tilt_rad, 1e-9);
  PositionLqrSettings bad = s;
  bad.max_braking_tilt_rad = M_PI / 2;
  EXPECT_NE(validate(bad).find("max_braking_tilt_rad"), std::string::npos);
}

// Far out the flight back cruises: it tracks a speed toward the reference that it can brake
// (at half the feedback tilt's acceleration) to v_back by the clip radius, capped at
// return_speed_m_s; speeding up is not braking, so it stays at the feedback tilt.
TEST(PositionLqr, FarOutTheFlightBackCruises) {
  PositionLqrSettings s;
  s.return_jerk_m_s3 = 0.0;  // the cruise law, not the shaped way back
  s.far_return = FarBlend{};  // and its near bounds (the far way back: below)
  const Eigen::Matrix3d K = PositionLqrController(firefly(), s).gains();
  const double v_back = K(0, 1) / K(0, 2) * s.max_position_error_m;
  const double a_brake = 0.5 * kGravity * std::tan(s.max_feedback_tilt_rad);
  const auto accel = [&](double x, double vx) {
    PositionLqrController c(firefly(), s);
    c.update(state(0.0, Vec3(x, 0, 0), Vec3(vx, 0, 0)), hoverReference(Vec3::Zero()));
    return c.lastAcceleration().x();
  };
  const double v5 = std::sqrt(v_back * v_back + 2.0 * a_brake * (5.0 - s.max_position_error_m));
  ASSERT_GT(v5, v_back + 0.5);
  // On the ramp at the target speed: the ramp's own deceleration, fed forward.
  ASSERT_LT(v5, s.return_speed_m_s - 0.5);
  EXPECT_NEAR(accel(5.0, -v5), a_brake, 1e-9);
  EXPECT_LT(accel(5.0, -v5 + 0.5), 0.0);  // well below the target: speed up
  EXPECT_GT(accel(5.0, -v5 - 0.2), a_brake);  // faster: brake harder
  EXPECT_NEAR(accel(40.0, -s.return_speed_m_s), 0.0, 1e-9);
  // From rest far out: the feedback tilt, toward the reference, not the braking tilt.
  PositionLqrController c(firefly(), s);
  AttitudeTarget t = c.update(state(0.0, Vec3(20.0, 0, 0)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(std::acos(t.R_d(2, 2)), s.max_feedback_tilt_rad, 1e-9);
  EXPECT_LT(t.R_d.col(2).x(), 0.0);
  // Carried away from the reference (or across the way back): the braking tilt.
  c.reset();
  t = c.update(state(0.0, Vec3(20.0, 0, 0), Vec3(5.0, 0, 0)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(std::acos(t.R_d(2, 2)), s.max_braking_tilt_rad, 1e-9);
  c.reset();
  t = c.update(state(0.0, Vec3(20.0, 0, 0), Vec3(0, 5.0, 0)), hoverReference(Vec3::Zero()));
  EXPECT_NEAR(std::acos(t.R_d(2, 2)), s.max_braking_tilt_rad, 1e-9);
  PositionLqrSettings bad = s;
  bad.return_gain_per_s = 0.0;
  EXPECT_NE(validate(bad).find("return_gain_per_s"), std::string::npos);
  bad = s;
  bad.return_speed_m_s = -1.0;
  EXPECT_NE(validate(bad).find("return_speed_m_s"), std::string::npos);
}

// Closed loop on a point mass (the attitude taken as commanded): from 20 m off at rest the
// cruise is home (within 0.2 m, slower than 0.2 m/s) sooner than the plain clipped law, does
// not overshoot by more than 0.3 m, and once on its way turns the thrust no faster than the
// plain law does (whose own turn where it reaches the clip radius sets the peak).
TEST(PositionLqr, TheCruiseComesHomeSoonerAndLevel) {
  const auto fly = [](const PositionLqrSettings& st, double* max_rate, double* overshoot) {
    PositionLqrController c(firefly(), st);
    Vec3 p(20.0, 0, 0), v = Vec3::Zero();
    const double dt = 0.005;
    Vec3 b3_prev = Vec3::UnitZ();
    *max_rate = 0.0;
    *overshoot = 0.0;
    for (int k = 0; k < 6000; ++k) {
      const double t = k * dt;
      const AttitudeTarget a = c.update(state(t, p, v), hoverReference(Vec3::Zero()));
      const Vec3 b3 = a.R_d.col(2);
      if (t > 0.5)
        *max_rate = std::max(*max_rate, std::acos(std::min(1.0, b3.dot(b3_prev))) / dt);
      b3_prev = b3;
      v += dt * (a.thrust_N / firefly().mass() * b3 - kGravity * Vec3::UnitZ());
      p += dt * v;
      *overshoot = std::max(*overshoot, -p.x());
      if (p.norm() < 0.2 && v.norm() < 0.2) return t;
    }
    return std::numeric_limits<double>::infinity();
  };
  PositionLqrSettings plain;
  plain.return_speed_m_s = 0.0;
  plain.return_jerk_m_s3 = 0.0;
  plain.far_return = FarBlend{};  // the near laws (the far way back: below)
  PositionLqrSettings cruise = plain;
  cruise.return_speed_m_s = PositionLqrSettings{}.return_speed_m_s;
  double rate_plain = 0.0, rate = 0.0, over = 0.0;
  const double t_plain = fly(plain, &rate_plain, &over);
  const double t_cruise = fly(cruise, &rate, &over);
  std::printf("home from 20 m: plain %.2f s, cruise %.2f s (max thrust turn %.2f rad/s, plain "
              "%.2f; overshoot %.2f m)\n", t_plain, t_cruise, rate, rate_plain, over);
  ASSERT_TRUE(std::isfinite(t_cruise));
  EXPECT_LT(t_cruise, 0.8 * t_plain);
  EXPECT_LT(over, 0.3);
  EXPECT_LE(rate, rate_plain + 0.05);
}

}  // namespace
}  // namespace so3nmpc

namespace so3nmpc {
namespace {

// The shaped way back, closed loop on a point mass (the attitude taken as commanded, so the
// thrust direction's turn rate is the commanded one): thrown 1.2 m off at 1.5 m/s outward (below
// the speed that brakes harder) or left 3 m off at rest, it comes home (within 0.1 m, slower than
// 0.1 m/s) without turning the thrust faster than 0.6 rad/s and tilted at most 9.6 deg (under the
// 10 deg that counts as recovered, with room for the attitude loop's lag), where the unshaped
// cruise law turns it at more than 1.1 rad/s (measured 1.19-1.51; shaped 0.32-0.44 rad/s, at
// most 9.2-9.4 deg with the 12 deg feedback tilt).
TEST(PositionLqr, TheShapedWayBackTurnsTheThrustSlowly) {
  struct Result {
    double home_s = std::numeric_limits<double>::infinity();
    double max_rate = 0.0, max_tilt = 0.0;
    double max_rate_s = 0.0;  ///< when
    bool returned = false;
  };
  const auto fly = [](const PositionLqrSettings& st, const Vec3& p0, const Vec3& v0) {
    PositionLqrController c(firefly(), st);
    Vec3 p = p0, v = v0;
    const double dt = 0.005;
    Vec3 b3_prev = Vec3::UnitZ();
    Mat3 R = Mat3::Identity();
    Result r;
    for (int k = 0; k < 4000; ++k) {
      const double t = k * dt;
      StateEstimate xk = state(t, p, v);
      xk.R_WB = R;  // the attitude as commanded
      const AttitudeTarget a = c.update(xk, hoverReference(Vec3::Zero()));
      R = a.R_d;
      r.returned = r.returned || c.returning();
      const Vec3 b3 = a.R_d.col(2);
      if (k > 10) {  // after the first 50 ms (the first step turns from level to the seed)
        const double rate = std::acos(std::min(1.0, b3.dot(b3_prev))) / dt;
        if (rate > r.max_rate) r.max_rate_s = t;
        r.max_rate = std::max(r.max_rate, rate);
      }
      r.max_tilt = std::max(r.max_tilt, std::acos(std::min(1.0, b3.z())));
      b3_prev = b3;
      v += dt * (a.thrust_N / firefly().mass() * b3 - kGravity * Vec3::UnitZ());
      p += dt * v;
      if (p.norm() < 0.1 && v.norm() < 0.1) {
        r.home_s = t;
        break;
      }
    }
    return r;
  };
  const PositionLqrSettings shaped;
  PositionLqrSettings cruise;
  cruise.return_jerk_m_s3 = 0.0;
  for (const auto& [p0, v0] : {std::pair{Vec3(0, -1.2, 0), Vec3(0, -1.5, 0)},
                               std::pair{Vec3(3.0, 0, 0), Vec3(0, 0, 0)}}) {
    const Result a = fly(shaped, p0, v0);
    const Result b = fly(cruise, p0, v0);
    std::printf("from (%.1f, %.1f) m at (%.1f, %.1f) m/s: shaped home in %.2f s, max thrust turn "
                "%.2f rad/s (at %.2f s), max tilt %.1f deg; cruise law %.2f s, %.2f rad/s\n",
                p0.x(), p0.y(), v0.x(), v0.y(), a.home_s, a.max_rate, a.max_rate_s,
                a.max_tilt * 180 / M_PI,
                b.home_s, b.max_rate);
    EXPECT_TRUE(a.returned);
    EXPECT_FALSE(b.returned);
    EXPECT_LT(a.home_s, 12.0);
    EXPECT_LT(a.max_rate, 0.6);
    EXPECT_LT(a.max_tilt, 9.6 * M_PI / 180);
    EXPECT_GT(b.max_rate, 1.1);
  }
  PositionLqrSettings bad;
  bad.return_jerk_m_s3 = -1.0;
  EXPECT_NE(validate(bad).find("return_jerk_m_s3"), std::string::npos);
}

// A slow loop (60 ms, beyond max_dt_s, where nothing integrates) still flies the shaped way
// back: the shaped reference moves on by max_dt_s per step instead of standing still.
TEST(PositionLqr, TheShapedWayBackMovesOnInASlowLoop) {
  PositionLqrController c(firefly());
  Vec3 p(3.0, 0, 0), v = Vec3::Zero();
  const double dt = 0.06;
  bool home = false;
  for (int k = 0; k < 500 && !home; ++k) {
    const AttitudeTarget a = c.update(state(k * dt, p, v), hoverReference(Vec3::Zero()));
    v += dt * (a.thrust_N / firefly().mass() * a.R_d.col(2) - kGravity * Vec3::UnitZ());
    p += dt * v;
    home = p.norm() < 0.1 && v.norm() < 0.1;
  }
  EXPECT_TRUE(home) << "at " << p.transpose() << " moving " << v.transpose();
}

}  // namespace
}  // namespace so3nmpc

namespace so3nmpc {
namespace {

// A moving goal: started 3 m off the spiral (1.9 m/s), the shaped way back flies onto it (the
// shaper works on the offset from the goal, so the goal's own motion is fed forward) and hands
// the spiral back, tracking it within 2 cm afterwards, the thrust turning at under 0.8 rad/s.
TEST(PositionLqr, TheShapedWayBackJoinsAMovingReference) {
  PositionLqrSettings st;
  st.rotor_drag_feedforward = false;  // the point mass has no rotor drag
  PositionLqrController c(firefly(), st);
  const SpiralReference spiral;
  const double dt = 0.005;
  Vec3 p = spiral.at(0.0).p_W + Vec3(3.0, 0, 0), v = spiral.at(0.0).v_W;
  bool returned = false, handed_back = false;
  double max_rate = 0.0, err_after = 0.0;
  Vec3 b3_prev = Vec3::UnitZ();
  for (int k = 0; k < 4000; ++k) {
    const double t = k * dt;
    const FlatReference r = spiral.at(t);
    const AttitudeTarget a = c.update(state(t, p, v), r);
    returned = returned || c.returning();
    handed_back = handed_back || (returned && !c.returning());
    const Vec3 b3 = a.R_d.col(2);
    if (k > 10) max_rate = std::max(max_rate, std::acos(std::min(1.0, b3.dot(b3_prev))) / dt);
    b3_prev = b3;
    if (handed_back) err_after = std::max(err_after, (p - r.p_W).norm());
    v += dt * (a.thrust_N / firefly().mass() * b3 - kGravity * Vec3::UnitZ());
    p += dt * v;
  }
  std::printf("onto the spiral from 3 m off: max thrust turn %.2f rad/s, error after hand-back "
              "%.3f m\n", max_rate, err_after);
  EXPECT_TRUE(returned);
  EXPECT_TRUE(handed_back);
  EXPECT_LT(err_after, 0.02);
  EXPECT_LT(max_rate, 0.8);
}

}  // namespace
}  // namespace so3nmpc

namespace so3nmpc {
namespace {

// The far way back (the shipped settings: 5-10 m, 30 deg, 10 m/s), closed loop on a point mass,
// with the shaped way back and with the cruise law alone: from 25 m at rest it comes home
// (within 1 m, slower than 0.5 m/s, the sweep's home) at least 1.5 s sooner than without it, at
// most 0.3 m past home, tilted at most the braking tilt (the shaped reference comes in above
// its braking profile and brakes harder, see ReturnShaper::step); from 4 m (inside start_m, as
// the flip's way back) it flies exactly as without it.
TEST(PositionLqr, FarOutTheWayBackIsFasterAndStillBrakesIn) {
  struct Result {
    double home_s = std::numeric_limits<double>::infinity();
    double overshoot = 0.0, max_tilt = 0.0;
    Vec3 p_end = Vec3::Zero();
  };
  const auto fly = [](const PositionLqrSettings& st, double x0) {
    PositionLqrController c(firefly(), st);
    Vec3 p(x0, 0, 0), v = Vec3::Zero();
    const double dt = 0.005;
    Result r;
    for (int k = 0; k < 4000; ++k) {
      const double t = k * dt;
      const AttitudeTarget a = c.update(state(t, p, v), hoverReference(Vec3::Zero()));
      const Vec3 b3 = a.R_d.col(2);
      r.max_tilt = std::max(r.max_tilt, std::acos(std::min(1.0, b3.z())));
      v += dt * (a.thrust_N / firefly().mass() * b3 - kGravity * Vec3::UnitZ());
      p += dt * v;
      r.overshoot = std::max(r.overshoot, -p.x());
      if (!std::isfinite(r.home_s) && p.norm() < 1.0 && v.norm() < 0.5) r.home_s = t;
    }
    r.p_end = p;
    return r;
  };
  for (const double jerk : {PositionLqrSettings{}.return_jerk_m_s3, 0.0}) {
    PositionLqrSettings far;
    far.return_jerk_m_s3 = jerk;  // 0: the cruise law
    PositionLqrSettings near_only = far;
    near_only.far_return = FarBlend{};  // off
    const Result slow = fly(near_only, 25.0), fast = fly(far, 25.0);
    std::printf("jerk %.0f: home from 25 m: %.2f s, far way back %.2f s (overshoot %.2f m, tilt "
                "%.1f deg)\n", jerk, slow.home_s, fast.home_s, fast.overshoot,
                fast.max_tilt * 180.0 / M_PI);
    ASSERT_TRUE(std::isfinite(fast.home_s));
    EXPECT_LT(fast.home_s, slow.home_s - 1.5);
    EXPECT_LT(fast.overshoot, 0.3);
    EXPECT_LE(fast.max_tilt, far.max_braking_tilt_rad + 1e-9);
    const Result a = fly(near_only, 4.0), b = fly(far, 4.0);
    EXPECT_EQ(a.home_s, b.home_s);
    EXPECT_EQ(a.p_end, b.p_end);
  }
}

}  // namespace
}  // namespace so3nmpc

namespace so3nmpc {
namespace {

// Thrown outward at 12 m/s while 0.7 m above the reference and climbing at 2 m/s (a fall
// arrested at full thrust, the attitude loop still braking its spin), the vertical loop asks
// for the least thrust: without the braking
// floor the tilt bound on that vertical leaves the horizontal speed all but unbraked; with it the
// command brakes at several m/s^2 within the tilt limit, and with the vehicle level and slow
// (no unwanted speed) the floor changes nothing.
TEST(PositionLqr, TheBrakingFloorGivesTheTiltAThrustToBrakeWith) {
  const auto braking = [](double floor, const Vec3& v) {
    PositionLqrSettings st;
    st.braking_thrust_floor = floor;
    PositionLqrController c(firefly(), st);
    c.innerLoopFollowed(false);  // the attitude loop still brakes the spin: the cruise law flies
    const AttitudeTarget a =
        c.update(state(0.0, Vec3(5.0, 0.0, 0.7), v), hoverReference(Vec3::Zero()));
    const Vec3 T = a.thrust_N * a.R_d.col(2);
    EXPECT_LE(std::atan2(std::hypot(T.x(), T.y()), T.z()), st.max_tilt_rad + 1e-9);
    return -T.x() / firefly().mass();  // horizontal deceleration [m/s^2]
  };
  const Vec3 thrown(12.0, 0.0, 2.0);
  const double without = braking(0.0, thrown), with = braking(0.6, thrown);
  std::printf("braking at 12 m/s while climbing: %.2f m/s^2 without the floor, %.2f with it\n",
              without, with);
  EXPECT_GT(with, 4.0);
  EXPECT_GT(with, without + 2.0);
  EXPECT_DOUBLE_EQ(braking(0.0, Vec3(0.5, 0.0, 0.0)), braking(0.6, Vec3(0.5, 0.0, 0.0)));
}

}  // namespace
}  // namespace so3nmpc
