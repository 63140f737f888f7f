// Rotor dynamics of the truth model: first-order lag on thrust with separate up/down time
// constants, saturation to [f_min, f_max], ideal rotors when dynamics are off.
#include <gtest/gtest.h>

#include <cmath>

#include "so3nmpc/sim/plant.hpp"

namespace so3nmpc {
namespace {

PlantSettings settings(double dt) {
  PlantSettings s;
  s.dt_s = dt;
  return s;
}

/// Steps `plant` until t_s and returns rotor 0's delivered thrust.
double thrustAt(Plant& plant, double t_s) {
  while (plant.time() < t_s - 1e-12) plant.step();
  return plant.state().rotor_thrust_N(0);
}

TEST(Motors, SpinUpReaches63PercentAtTauUp) {
  const VehicleParams p = fireflyParams();  // tau_up 12.5 ms, tau_down 25 ms
  // Steps that divide tau_up land on it exactly; the exact discretisation makes the result
  // independent of the step size.
  for (double dt : {5e-4, 2.5e-4, 1e-4}) {
    Plant plant(p, settings(dt));
    PlantState x0 = hoverState(Vec3(0, 0, 10));
    x0.rotor_thrust_N = RotorVec::Constant(6, 1.0);
    plant.reset(x0);
    plant.setCommand(RotorVec::Constant(6, 5.0));
    const double f = thrustAt(plant, p.motor_tau_up_s);
    EXPECT_NEAR((f - 1.0) / 4.0, 1.0 - std::exp(-1.0), 1e-9) << "dt = " << dt;
  }
  // With 1 ms steps tau_up = 12.5 steps: after 13 steps the response is 1 - exp(-13/12.5).
  Plant plant(p, settings(1e-3));
  PlantState x0 = hoverState(Vec3(0, 0, 10));
  x0.rotor_thrust_N = RotorVec::Constant(6, 1.0);
  plant.reset(x0);
  plant.setCommand(RotorVec::Constant(6, 5.0));
  const double f13 = thrustAt(plant, 0.013);
  EXPECT_NEAR((f13 - 1.0) / 4.0, 1.0 - std::exp(-0.013 / p.motor_tau_up_s), 1e-9);
}

TEST(Motors, SpinDownUsesTauDown) {
  const VehicleParams p = fireflyParams();
  Plant plant(p, settings(5e-4));
  PlantState x0 = hoverState(Vec3(0, 0, 10));
  x0.rotor_thrust_N = RotorVec::Constant(6, 5.0);
  plant.reset(x0);
  plant.setCommand(RotorVec::Constant(6, 1.0));
  // At tau_up a spin-down has gone much less far than 63 %: the slower constant is used.
  const double at_tau_up = thrustAt(plant, p.motor_tau_up_s);
  EXPECT_NEAR((5.0 - at_tau_up) / 4.0, 1.0 - std::exp(-p.motor_tau_up_s / p.motor_tau_down_s), 1e-9);
  const double at_tau_down = thrustAt(plant, p.motor_tau_down_s);
  EXPECT_NEAR((5.0 - at_tau_down) / 4.0, 1.0 - std::exp(-1.0), 1e-9);
}

TEST(Motors, CommandAndStateSaturate) {
  const VehicleParams p = fireflyParams();
  Plant plant(p, settings(1e-3));
  plant.reset(hoverState(Vec3(0, 0, 10)));
  RotorVec cmd = RotorVec::Constant(6, 100.0);
  cmd(1) = -7.0;
  plant.setCommand(cmd);
  EXPECT_DOUBLE_EQ(plant.command()(0), p.f_max_N);
  EXPECT_DOUBLE_EQ(plant.command()(1), p.f_min_N);
  double peak = 0.0, low = 1e9;
  for (int k = 0; k < 500; ++k) {
    plant.step();
    peak = std::max(peak, plant.state().rotor_thrust_N(0));
    low = std::min(low, plant.state().rotor_thrust_N(1));
  }
  EXPECT_LE(peak, p.f_max_N);
  EXPECT_NEAR(peak, p.f_max_N, 1e-6);  // 40 tau_up later it is there
  EXPECT_GE(low, p.f_min_N);
  EXPECT_NEAR(low, p.f_min_N, 1e-6);
}

TEST(Motors, IdealRotorsFollowTheCommandAtOnce) {
  PlantSettings s = settings(1e-3);
  s.motor_dynamics = false;
  Plant plant(fireflyParams(), s);
  plant.reset(hoverState(Vec3(0, 0, 10)));
  plant.setCommand(RotorVec::Constant(6, 4.0));
  plant.step();
  EXPECT_DOUBLE_EQ(plant.state().rotor_thrust_N(3), 4.0);
}

TEST(Motors, NonFiniteCommandEntryKeepsThePreviousOne) {
  Plant plant(fireflyParams(), settings(1e-3));
  plant.reset(hoverState(Vec3(0, 0, 10)));
  plant.setCommand(RotorVec::Constant(6, 3.0));
  RotorVec bad = RotorVec::Constant(6, 4.0);
  bad(2) = std::nan("");
  bad(4) = INFINITY;
  plant.setCommand(bad);
  EXPECT_DOUBLE_EQ(plant.command()(0), 4.0);
  EXPECT_DOUBLE_EQ(plant.command()(2), 3.0);
  EXPECT_DOUBLE_EQ(plant.command()(4), 3.0);
  EXPECT_THROW(plant.setCommand(RotorVec::Constant(4, 1.0)), std::invalid_argument);
}

}  // namespace
}  // namespace so3nmpc
