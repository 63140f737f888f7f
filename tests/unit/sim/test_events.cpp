// The plant's event timeline: rotor failures (total and partial), force/torque impulses and
// attitude resets happen when and as scheduled; bad events are rejected by name.
#include <gtest/gtest.h>

#include <cmath>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/sim/plant.hpp"

namespace so3nmpc {
namespace {

PlantSettings dragFree() {
  PlantSettings s;
  s.aero.rotor_drag = false;
  return s;
}

void runUntil(Plant& plant, double t_s) {
  while (plant.time() < t_s - 1e-12) plant.step();
}

TEST(Events, RotorFailureRemovesThatRotorsThrustAndTorque) {
  const VehicleParams p = fireflyParams();
  const Vehicle v(p);
  Plant plant(p, dragFree(), {PlantEvent::rotorFailure(0.5, 2), PlantEvent::rotorFailure(0.5, 4, 0.5)});
  plant.reset(hoverState(Vec3(0, 0, 10)));
  const double hover = v.hoverThrustPerRotor();
  plant.setCommand(RotorVec::Constant(6, hover));
  runUntil(plant, 0.5);
  EXPECT_DOUBLE_EQ(plant.state().rotor_thrust_N(2), hover);  // not yet
  const Vec3 w_before = plant.state().omega_B;
  plant.step();
  EXPECT_DOUBLE_EQ(plant.state().rotor_thrust_N(2), 0.0);
  EXPECT_DOUBLE_EQ(plant.state().rotor_thrust_N(4), 0.5 * hover);
  EXPECT_DOUBLE_EQ(plant.rotorEfficiency()(2), 0.0);
  EXPECT_DOUBLE_EQ(plant.rotorEfficiency()(4), 0.5);
  // The body now turns the way the missing thrust's moment says: -A(:,2) h - 0.5 A(:,4) h.
  const Vec3 dM = -(v.momentAllocation().col(2) + 0.5 * v.momentAllocation().col(4)) * hover;
  const Vec3 alpha = (plant.state().omega_B - w_before) / plant.settings().dt_s;
  const Vec3 expected = v.inertiaInverse() * dM;
  EXPECT_LT((alpha - expected).norm(), 1e-6 * expected.norm());
  EXPECT_LT(plant.state().v_W.z(), 0.0);  // and it starts to sink
}

TEST(Events, ImpulseChangesMomentumByForceTimesDuration) {
  const VehicleParams p = fireflyParams();
  const Vec3 F(3.0, -2.0, 1.0);
  const Vec3 tau(0.05, 0.0, 0.0);  // about a principal axis: no gyroscopic coupling
  const double d = 0.1;
  Plant quiet(p, dragFree());
  Plant kicked(p, dragFree(), {PlantEvent::impulse(0.2, F, Vec3::Zero(), d),
                               PlantEvent::impulse(0.25, Vec3::Zero(), tau, d)});
  for (Plant* pl : {&quiet, &kicked}) {
    pl->reset(hoverState(Vec3(0, 0, 10)));
    runUntil(*pl, 0.6);
  }
  const Vec3 dp = p.mass_kg * (kicked.state().v_W - quiet.state().v_W);
  // The torque tilts the body after 0.25 s, turning part of the thrust sideways, so compare the
  // force impulse before the torque has had an effect...
  Plant only_force(p, dragFree(), {PlantEvent::impulse(0.2, F, Vec3::Zero(), d)});
  only_force.reset(hoverState(Vec3(0, 0, 10)));
  runUntil(only_force, 0.6);
  Plant base(p, dragFree());
  base.reset(hoverState(Vec3(0, 0, 10)));
  runUntil(base, 0.6);
  const Vec3 dp_force = p.mass_kg * (only_force.state().v_W - base.state().v_W);
  EXPECT_LT((dp_force - F * d).norm(), 1e-9);
  // ... and the angular impulse: J_xx (w_x - w_x0) = tau_x d.
  const double dL = p.inertia_kgm2(0, 0) * (kicked.state().omega_B.x() - quiet.state().omega_B.x());
  EXPECT_NEAR(dL, tau.x() * d, 1e-9);
  EXPECT_GT(std::abs(dp.y()), 0.0);
}

TEST(Events, SetAttitudeOverwritesRotationAndRate) {
  const Mat3 upside_down = so3::exp(Vec3(M_PI, 0, 0));
  const Vec3 w(0.0, 1.0, 0.0);
  Plant plant(fireflyParams(), dragFree(), {PlantEvent::setAttitude(1.0, upside_down, w)});
  plant.reset(hoverState(Vec3(0, 0, 5)));
  runUntil(plant, 1.0);
  EXPECT_LT(so3::angle(plant.state().R_WB), 1e-9);  // still level up to the event
  const Vec3 p_before = plant.state().p_W, v_before = plant.state().v_W;
  plant.step();
  const double h = plant.settings().dt_s;
  // One step after the reset: R ~ R_set exp(h w) (rate nearly constant over one step).
  EXPECT_LT(so3::angle((upside_down * so3::exp(h * w)).transpose() * plant.state().R_WB), 1e-5);
  EXPECT_LT((plant.state().omega_B - w).norm(), 1e-3);
  EXPECT_LT((plant.state().p_W - p_before).norm(), 1e-4);  // position and velocity kept
  EXPECT_LT((plant.state().v_W - v_before).norm(), 0.03);
  // Upside down, the thrust now accelerates it downwards at about 2 g.
  runUntil(plant, 1.02);
  EXPECT_LT(plant.state().v_W.z(), -0.3);
}

TEST(Events, UnsortedEventsFireInTimeOrder) {
  Plant plant(fireflyParams(), dragFree(),
              {PlantEvent::rotorFailure(0.3, 1), PlantEvent::rotorFailure(0.1, 0)});
  plant.reset(hoverState(Vec3(0, 0, 5)));
  runUntil(plant, 0.2);
  EXPECT_DOUBLE_EQ(plant.rotorEfficiency()(0), 0.0);
  EXPECT_DOUBLE_EQ(plant.rotorEfficiency()(1), 1.0);
  runUntil(plant, 0.4);
  EXPECT_DOUBLE_EQ(plant.rotorEfficiency()(1), 0.0);
  // reset() rearms the timeline and restores the rotors.
  plant.reset(hoverState(Vec3(0, 0, 5)));
  EXPECT_DOUBLE_EQ(plant.rotorEfficiency()(0), 1.0);
  runUntil(plant, 0.2);
  EXPECT_DOUBLE_EQ(plant.rotorEfficiency()(0), 0.0);
}

void expectRejected(const PlantEvent& ev, const std::string& field) {
  try {
    Plant plant(fireflyParams(), PlantSettings{}, {ev});
    FAIL() << "accepted an event with a bad " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(Events, BadEventsAreRejectedByName) {
  expectRejected(PlantEvent::rotorFailure(1.0, 6), "rotor");
  expectRejected(PlantEvent::rotorFailure(1.0, -1), "rotor");
  expectRejected(PlantEvent::rotorFailure(1.0, 0, 1.5), "efficiency");
  expectRejected(PlantEvent::rotorFailure(-1.0, 0), "t_s");
  expectRejected(PlantEvent::impulse(1.0, Vec3::UnitX(), Vec3::Zero(), 0.0), "duration_s");
  Mat3 not_rotation = Mat3::Identity();
  not_rotation(0, 1) = 0.1;
  expectRejected(PlantEvent::setAttitude(1.0, not_rotation, Vec3::Zero()), "R_WB");
}

}  // namespace
}  // namespace so3nmpc
