// Closed-loop hover under the geometric controller: the foundation's acceptance test (within
// 1 cm after 2 s in the noiseless plant), plus recovery from a perturbed start, a truth
// vehicle that differs from the model, and noise with delay.
#include <gtest/gtest.h>

#include <cmath>

#include "so3nmpc/control/geometric_controller.hpp"
#include "so3nmpc/io/vehicle_config.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/registry.hpp"
#include "so3nmpc/scenario/runner.hpp"

namespace so3nmpc {
namespace {

double maxErrorAfter(const RunResult& r, double t0) {
  double m = 0.0;
  for (const LogRow& row : r.log.rows)
    if (row.t_s >= t0) m = std::max(m, (row.p_W - row.p_ref_W).norm());
  return m;
}

RunResult fly(const Scenario& s, const Vehicle& model) {
  auto c = makeController("geometric", model);
  return runScenario(s, model, *c);
}

TEST(Hover, HoldsWithinOneCentimetreAfterTwoSeconds) {
  const Vehicle v(fireflyParams());
  const RunResult r = fly(makeScenario("hover"), v);
  EXPECT_LE(maxErrorAfter(r, 2.0), 0.01);
  EXPECT_FALSE(r.metrics.crashed);
  EXPECT_EQ(r.metrics.command_violations, 0);
  EXPECT_NEAR(r.metrics.duration_s, 10.0, 1e-9);
  EXPECT_LT(r.metrics.rms_heading_error_rad, 1e-6);
  RecordProperty("max_error_after_2s_m", std::to_string(maxErrorAfter(r, 2.0)));
}

TEST(Hover, RecoversFromAPerturbedStart) {
  const Vehicle v(fireflyParams());
  Scenario s = makeScenario("hover");
  s.initial_state.p_W += Vec3(0.3, -0.2, 0.1);
  s.initial_state.v_W = Vec3(0.5, 0.2, -0.3);
  s.initial_state.R_WB = so3::exp(Vec3(0.35, -0.2, 0.3));  // 27 deg off, 17 deg of yaw
  s.initial_state.omega_B = Vec3(1.0, -1.0, 0.5);
  const RunResult r = fly(s, v);
  std::printf("perturbed hover: max error after 2 s %.4f m, after 3 s %.4f m\n", maxErrorAfter(r, 2.0),
              maxErrorAfter(r, 3.0));
  EXPECT_LE(maxErrorAfter(r, 2.0), 0.01);
  EXPECT_LE(maxErrorAfter(r, 3.0), 0.002);
  EXPECT_LT(std::abs(so3::heading(r.log.rows.back().R_WB)), 1e-3);
  EXPECT_FALSE(r.metrics.crashed);
  EXPECT_LT(r.metrics.recovery_time_s, 1.5);
}

TEST(Hover, RotorSFireflyTruthAgainstThePaperModel) {
  // The plant flies RotorS's Firefly (heavier, different k_F and f_max) while the controller
  // believes the paper's numbers: a steady sag, no crash, bounded error.
  const Vehicle model(fireflyParams());
  Scenario s = makeScenario("hover");
  s.plant_vehicle = loadVehicleConfig(std::string(SO3NMPC_CONFIG_DIR) + "/vehicles/rotors_firefly.yaml");
  const RunResult r = fly(s, model);
  const double sag = 1.0 - r.log.rows.back().p_W.z();
  const double expected = (s.plant_vehicle->mass_kg - model.mass()) * kGravity /
                          (model.mass() * LeePositionGains{}.k_position_1_s2.z());
  EXPECT_NEAR(sag, expected, 0.1 * expected);
  EXPECT_FALSE(r.metrics.crashed);
  // With its own model the same vehicle hovers exactly.
  const Vehicle rotors(*s.plant_vehicle);
  EXPECT_LE(maxErrorAfter(fly(s, rotors), 2.0), 1e-6);
}

TEST(Hover, NoiseAndDelayStayBounded) {
  const Vehicle v(fireflyParams());
  ScenarioOptions o;
  o.noise = true;
  o.delay_s = 0.005;
  const RunResult r = fly(makeScenario("hover", o), v);
  std::printf("hover with noise and 5 ms delay: rms %.4f m, max %.4f m\n",
              r.metrics.rms_position_error_m, r.metrics.max_position_error_m);
  EXPECT_FALSE(r.metrics.crashed);
  EXPECT_EQ(r.metrics.command_violations, 0);
  // Noise through the asymmetric motor lag (spin-up faster than spin-down) rectifies into a
  // small mean climb that the integrator-free Lee law does not remove; a few centimetres.
  EXPECT_LT(r.metrics.rms_position_error_m, 0.04);
  EXPECT_LT(r.metrics.rms_heading_error_rad, 0.01);
}

}  // namespace
}  // namespace so3nmpc
