// Closed-loop 1 m position step under the geometric controller: no more than 10 % overshoot,
// settles (2 % band) and ends on the target, with bounded cross-coupling into altitude.
#include <gtest/gtest.h>

#include <cmath>

#include "so3nmpc/control/geometric_controller.hpp"
#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/registry.hpp"
#include "so3nmpc/scenario/runner.hpp"

namespace so3nmpc {
namespace {

TEST(Step, SettlesWithAtMostTenPercentOvershoot) {
  const Vehicle v(fireflyParams());
  auto c = makeController("geometric", v);
  const RunResult r = runScenario(makeScenario("step"), v, *c);
  const Metrics& m = r.metrics;
  ASSERT_TRUE(m.overshoot_fraction && m.settling_time_s);
  std::printf("step: overshoot %.2f %%, settling %.3f s, solve median %.2f us\n",
              100.0 * *m.overshoot_fraction, *m.settling_time_s, m.solve_time_us.median);
  EXPECT_LE(*m.overshoot_fraction, 0.10);
  EXPECT_TRUE(std::isfinite(*m.settling_time_s));
  EXPECT_LT(*m.settling_time_s, 3.0);
  const LogRow& last = r.log.rows.back();
  EXPECT_LT((last.p_W - Vec3(1, 0, 1)).norm(), 0.01);
  double z_dev = 0.0, y_dev = 0.0;
  for (const LogRow& row : r.log.rows) {
    z_dev = std::max(z_dev, std::abs(row.p_W.z() - 1.0));
    y_dev = std::max(y_dev, std::abs(row.p_W.y()));
  }
  EXPECT_LT(z_dev, 0.05);
  EXPECT_LT(y_dev, 0.01);
  EXPECT_FALSE(m.crashed);
  EXPECT_EQ(m.command_violations, 0);
  // It moves: half way there within 0.8 s of the step.
  const LogRow& at_1_8 = r.log.rows[static_cast<std::size_t>(1.8 * 200)];
  ASSERT_NEAR(at_1_8.t_s, 1.8, 1e-9);
  EXPECT_GT(at_1_8.p_W.x(), 0.5);
}

TEST(Step, PseudoInverseClippingAlsoSettles) {
  // The RotorS baseline allocation flies the same step (it saturates at the start too).
  const Vehicle v(fireflyParams());
  GeometricSettings s;
  s.attitude.allocation = AllocationMethod::kPseudoInverseClip;
  auto c = makeGeometricController(v, s);
  const RunResult r = runScenario(makeScenario("step"), v, *c);
  EXPECT_LE(*r.metrics.overshoot_fraction, 0.10);
  EXPECT_LT((r.log.rows.back().p_W - Vec3(1, 0, 1)).norm(), 0.01);
}

}  // namespace
}  // namespace so3nmpc
