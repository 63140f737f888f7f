// The truth model's equations and its Lie-group RK4 step: R stays on SO(3), the method has
// order 4, invariants are kept, forces and moments have the right signs and sizes.
#include <gtest/gtest.h>

#include <cmath>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/sim/plant.hpp"
#include "so3nmpc/sim/rigid_body.hpp"

namespace so3nmpc {
namespace {

AeroSettings noDrag() {
  AeroSettings a;
  a.rotor_drag = false;
  return a;
}

TEST(RigidBody, MillionPlantStepsKeepRotationOrthonormalAndInvariants) {
  PlantSettings s;
  s.aero = noDrag();
  s.motor_dynamics = false;
  const VehicleParams p = fireflyParams();
  Plant plant(p, s);
  PlantState x0;
  x0.R_WB = so3::exp(Vec3(0.3, -1.1, 2.0));
  x0.omega_B = Vec3(2.0, -3.0, 5.0);  // about no principal axis: the body tumbles
  x0.rotor_thrust_N = RotorVec::Zero(6);
  plant.reset(x0);
  plant.setCommand(RotorVec::Zero(6));  // torque-free: only gravity acts
  const Mat3 J = plant.vehicle().inertia();
  const Vec3 L0 = x0.R_WB * J * x0.omega_B;
  const double E0 = 0.5 * x0.omega_B.dot(J * x0.omega_B);
  double worst = 0.0;
  for (int k = 0; k < 1000000; ++k) {
    plant.step();
    if (k % 1000 == 0) worst = std::max(worst, so3::orthonormalityError(plant.state().R_WB));
  }
  const PlantState& x = plant.state();
  worst = std::max(worst, so3::orthonormalityError(x.R_WB));
  EXPECT_LE(worst, 1e-9);
  EXPECT_GT(x.R_WB.determinant(), 0.0);
  const Vec3 L = x.R_WB * J * x.omega_B;
  const double E = 0.5 * x.omega_B.dot(J * x.omega_B);
  EXPECT_LT((L - L0).norm() / L0.norm(), 1e-6) << "angular momentum drift";
  EXPECT_LT(std::abs(E - E0) / E0, 1e-6) << "energy drift";
  // Free fall for 1000 s: v = -g t exactly in a torque-free, drag-free fall.
  EXPECT_NEAR(x.v_W.z(), -kGravity * 1000.0, 1e-6 * kGravity * 1000.0);
  std::printf("orthonormality after 1e6 steps: %.3g\n", worst);
}

/// Torque-free tumbling for T seconds with step h; returns the final body state.
RigidBodyState tumble(const RigidBodyModel& m, double h, double T) {
  RigidBodyState x;
  x.R_WB = so3::exp(Vec3(0.2, 0.1, -0.4));
  x.omega_B = Vec3(6.0, -9.0, 12.0);
  const RotorVec f = RotorVec::Constant(6, 2.0);  // equal thrusts: zero net moment
  const int n = static_cast<int>(std::lround(T / h));
  for (int k = 0; k < n; ++k) m.step(&x, f, f, f, ExternalWrench{}, h);
  return x;
}

double stateError(const RigidBodyState& a, const RigidBodyState& b) {
  return so3::log(a.R_WB.transpose() * b.R_WB).norm() + (a.omega_B - b.omega_B).norm() +
         (a.v_W - b.v_W).norm() + (a.p_W - b.p_W).norm();
}

TEST(RigidBody, StepHasOrderFour) {
  const RigidBodyModel m(Vehicle(fireflyParams()), noDrag());
  const double T = 0.5;
  const RigidBodyState ref = tumble(m, 1e-5, T);
  const double e1 = stateError(tumble(m, 4e-3, T), ref);
  const double e2 = stateError(tumble(m, 2e-3, T), ref);
  const double e3 = stateError(tumble(m, 1e-3, T), ref);
  const double order12 = std::log2(e1 / e2), order23 = std::log2(e2 / e3);
  std::printf("errors %.3g %.3g %.3g, observed orders %.2f %.2f\n", e1, e2, e3, order12, order23);
  EXPECT_GT(order12, 3.7);
  EXPECT_LT(order12, 4.3);
  EXPECT_GT(order23, 3.7);
  EXPECT_LT(order23, 4.3);
}

TEST(RigidBody, GravityThrustAndMomentSigns) {
  const Vehicle v(fireflyParams());
  const RigidBodyModel m(v, noDrag());
  Vec3 a, alpha;
  // No thrust: free fall, no rotation.
  m.accelerations(Mat3::Identity(), Vec3::Zero(), Vec3::Zero(), RotorVec::Zero(6), {}, &a, &alpha);
  EXPECT_LT((a - Vec3(0, 0, -kGravity)).norm(), 1e-15);
  EXPECT_LT(alpha.norm(), 1e-15);
  // Hover thrust, level: equilibrium.
  const RotorVec hover = RotorVec::Constant(6, v.hoverThrustPerRotor());
  m.accelerations(Mat3::Identity(), Vec3::Zero(), Vec3::Zero(), hover, {}, &a, &alpha);
  EXPECT_LT(a.norm(), 1e-12);
  EXPECT_LT(alpha.norm(), 1e-12);
  // Tilted 30 deg about x: the thrust pushes towards -y (b3 = [0, -sin, cos]).
  const Mat3 R = so3::exp(Vec3(M_PI / 6, 0, 0));
  m.accelerations(R, Vec3::Zero(), Vec3::Zero(), hover, {}, &a, &alpha);
  EXPECT_NEAR(a.y(), -kGravity * std::sin(M_PI / 6), 1e-12);
  EXPECT_NEAR(a.z(), kGravity * (std::cos(M_PI / 6) - 1.0), 1e-12);
  // Rotor 0 alone (hub at +30 deg, CCW): at +y it lifts the left side (positive roll), at +x
  // it lifts the nose (negative pitch about +y), and its CCW spin yaws the body clockwise.
  RotorVec f = RotorVec::Zero(6);
  f(0) = 1.0;
  m.accelerations(Mat3::Identity(), Vec3::Zero(), Vec3::Zero(), f, {}, &a, &alpha);
  EXPECT_GT(alpha.x(), 0.0);
  EXPECT_LT(alpha.y(), 0.0);
  EXPECT_LT(alpha.z(), 0.0);
  const Vec3 M = v.inertia() * alpha;
  EXPECT_NEAR(M.x(), 0.215 * std::sin(M_PI / 6), 1e-12);
  EXPECT_NEAR(M.y(), -0.215 * std::cos(M_PI / 6), 1e-12);
  EXPECT_NEAR(M.z(), -0.0365, 1e-12);
  // Gyroscopic term: omega x J omega with J diagonal.
  const Vec3 w(1.0, 2.0, 0.0);
  m.accelerations(Mat3::Identity(), Vec3::Zero(), w, hover, {}, &a, &alpha);
  const Vec3 expected = v.inertiaInverse() * (-w.cross(v.inertia() * w));
  EXPECT_LT((alpha - expected).norm(), 1e-12);
  EXPECT_GT(std::abs(expected.z()), 1e-3);
}

TEST(RigidBody, RotorDragOpposesHorizontalAirVelocity) {
  VehicleParams p = fireflyParams();
  const Vehicle v(p);
  const RigidBodyModel m(v, AeroSettings{});
  const RotorVec hover = RotorVec::Constant(6, v.hoverThrustPerRotor());
  const double w_rotor = std::sqrt(v.hoverThrustPerRotor() / p.thrust_constant);
  const double c_total = 6.0 * p.rotor_drag_coefficient * w_rotor;
  Vec3 a, alpha;
  // Level, moving +x at 2 m/s: F = -sum c w v.
  m.accelerations(Mat3::Identity(), Vec3(2.0, 0, 0), Vec3::Zero(), hover, {}, &a, &alpha);
  EXPECT_NEAR(a.x(), -c_total * 2.0 / p.mass_kg, 1e-12);
  EXPECT_NEAR(a.y(), 0.0, 1e-12);
  EXPECT_NEAR(a.z(), 0.0, 1e-12);
  EXPECT_LT(alpha.norm(), 1e-12);  // symmetric hubs in one plane: no net moment
  // Along the rotor axis there is no rotor drag.
  m.accelerations(Mat3::Identity(), Vec3(0, 0, 3.0), Vec3::Zero(), hover, {}, &a, &alpha);
  EXPECT_LT(a.norm(), 1e-12);
  // Yawed 90 deg, moving +x in W = -y in B: the drag still opposes the motion in W.
  const Mat3 Rz = so3::exp(Vec3(0, 0, M_PI / 2));
  m.accelerations(Rz, Vec3(2.0, 0, 0), Vec3::Zero(), hover, {}, &a, &alpha);
  EXPECT_NEAR(a.x(), -c_total * 2.0 / p.mass_kg, 1e-12);
  // Wind: the same air velocity gives the same force.
  AeroSettings windy;
  windy.wind_W = Vec3(-2.0, 0, 0);
  const RigidBodyModel mw(v, windy);
  mw.accelerations(Mat3::Identity(), Vec3::Zero(), Vec3::Zero(), hover, {}, &a, &alpha);
  EXPECT_NEAR(a.x(), -c_total * 2.0 / p.mass_kg, 1e-12);
  // Yaw rate moves each hub tangentially; drag at the hubs opposes the rotation.
  m.accelerations(Mat3::Identity(), Vec3::Zero(), Vec3(0, 0, 1.0), hover, {}, &a, &alpha);
  EXPECT_LT(alpha.z(), 0.0);
  EXPECT_NEAR(v.inertia()(2, 2) * alpha.z(), -c_total * 0.215 * 0.215, 1e-12);
}

TEST(RigidBody, LinearBodyDrag) {
  const Vehicle v(fireflyParams());
  AeroSettings aero = noDrag();
  aero.linear_drag_N_s_m = Vec3(0.1, 0.2, 0.3);
  const RigidBodyModel m(v, aero);
  const RotorVec hover = RotorVec::Constant(6, v.hoverThrustPerRotor());
  Vec3 a, alpha;
  m.accelerations(Mat3::Identity(), Vec3(1.0, -2.0, 0.5), Vec3::Zero(), hover, {}, &a, &alpha);
  EXPECT_LT((a * v.mass() - Vec3(-0.1, 0.4, -0.15)).norm(), 1e-12);
}

}  // namespace
}  // namespace so3nmpc
