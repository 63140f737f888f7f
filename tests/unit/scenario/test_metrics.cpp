// Metrics from hand-made logs whose right answers are known.
#include <gtest/gtest.h>

#include <cmath>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/scenario/metrics.hpp"

namespace so3nmpc {
namespace {

LogRow row(double t, const Vec3& p, const Vec3& ref = Vec3::Zero()) {
  LogRow r;
  r.t_s = t;
  r.p_W = p;
  r.p_ref_W = ref;
  r.thrust_cmd_N = RotorVec::Constant(6, 2.5);
  return r;
}

TEST(Metrics, PositionAndHeadingErrors) {
  RunLog log;
  log.rotor_count = 6;
  log.rows = {row(0.0, Vec3(0, 0, 1), Vec3(0, 0, 1)), row(0.1, Vec3(0.3, 0, 1), Vec3(0, 0, 1)),
              row(0.2, Vec3(0, 0.4, 1), Vec3(0, 0, 1)), row(0.3, Vec3(0, 0, 1), Vec3(0, 0, 1))};
  // Heading error wraps: reference pi - 0.1, heading -pi + 0.1 is 0.2 away, not 2 pi - 0.2.
  log.rows[1].yaw_ref_rad = M_PI - 0.1;
  log.rows[1].R_WB = so3::exp(Vec3(0, 0, -M_PI + 0.1));
  const Metrics m = computeMetrics(log, MetricsSpec{}, 0.0, 6.13);
  EXPECT_NEAR(m.rms_position_error_m, std::sqrt((0.09 + 0.16) / 4.0), 1e-12);
  EXPECT_NEAR(m.max_position_error_m, 0.4, 1e-12);
  EXPECT_NEAR(m.rms_heading_error_rad, std::sqrt(0.04 / 4.0), 1e-9);
  EXPECT_FALSE(m.crashed);
  EXPECT_EQ(m.steps, 4);
  EXPECT_NEAR(m.duration_s, 0.3, 1e-12);
}

TEST(Metrics, AltitudeLossAndRecoveryFromTheEvaluationStart) {
  RunLog log;
  log.rotor_count = 6;
  for (int k = 0; k <= 40; ++k) {
    const double t = 0.1 * k;
    LogRow r = row(t, Vec3(0, 0, 5.0));
    if (t >= 1.0 && t < 2.5) {
      r.p_W.z() = 5.0 - std::sin(M_PI * (t - 1.0) / 1.5);  // dips 1 m
      r.R_WB = so3::exp(Vec3(0.5, 0, 0));                  // tilted 29 deg
      r.omega_B = Vec3(1.0, 0, 0);
    }
    log.rows.push_back(r);
  }
  log.rows[3].p_W.z() = 4.0;  // a dip before the evaluation start does not count
  MetricsSpec spec;
  spec.evaluation_start_s = 1.0;
  const Metrics m = computeMetrics(log, spec, 0.0, 6.13);
  double z_min = 5.0;
  for (const LogRow& r : log.rows)
    if (r.t_s >= 1.0) z_min = std::min(z_min, r.p_W.z());
  EXPECT_NEAR(m.altitude_loss_m, 5.0 - z_min, 1e-12);
  EXPECT_GT(m.altitude_loss_m, 0.99);
  EXPECT_NEAR(m.recovery_time_s, 1.5, 1e-9);  // level and still from t = 2.5 on
  // Still tilted at the end: never recovered.
  log.rows.back().R_WB = so3::exp(Vec3(0.3, 0, 0));
  EXPECT_TRUE(std::isnan(computeMetrics(log, spec, 0.0, 6.13).recovery_time_s));
  // A slow rate alone also counts as not recovered.
  log.rows.back().R_WB = Mat3::Identity();
  log.rows.back().omega_B = Vec3(0, 0, 0.6);
  EXPECT_TRUE(std::isnan(computeMetrics(log, spec, 0.0, 6.13).recovery_time_s));
}

TEST(Metrics, CrashedOnGroundOrNonFinite) {
  RunLog log;
  log.rotor_count = 6;
  log.rows = {row(0.0, Vec3(0, 0, 1)), row(0.1, Vec3(0, 0, -0.01))};
  EXPECT_TRUE(computeMetrics(log, {}, 0.0, 6.13).crashed);
  log.rows[1].p_W.z() = 0.5;
  EXPECT_FALSE(computeMetrics(log, {}, 0.0, 6.13).crashed);
  log.rows[1].omega_B.y() = std::nan("");
  const Metrics m = computeMetrics(log, {}, 0.0, 6.13);
  EXPECT_TRUE(m.crashed);
  EXPECT_TRUE(std::isnan(m.recovery_time_s));
}

TEST(Metrics, SolverStatisticsAndSaturation) {
  RunLog log;
  log.rotor_count = 6;
  for (int k = 0; k < 100; ++k) {
    LogRow r = row(0.005 * k, Vec3::Zero());
    r.compute_time_us = k + 1.0;  // 1..100
    r.qp_iterations = k % 5;
    if (k < 10) r.status = ControlStatus::kRelaxed;
    if (k == 50) r.status = ControlStatus::kFallback;
    if (k >= 80) r.thrust_cmd_N(2) = 6.13;  // 20 % at f_max
    if (k == 99) r.command_valid = false;
    log.rows.push_back(r);
  }
  const Metrics m = computeMetrics(log, {}, 0.0, 6.13);
  EXPECT_NEAR(m.solve_time_us.median, 50.5, 1e-12);
  EXPECT_NEAR(m.solve_time_us.p99, 99.01, 1e-9);
  EXPECT_DOUBLE_EQ(m.solve_time_us.max, 100.0);
  EXPECT_DOUBLE_EQ(m.qp_iterations.median, 2.0);
  EXPECT_EQ(m.qp_iterations.max, 4);
  EXPECT_EQ(m.relaxed_steps, 10);
  EXPECT_EQ(m.failed_steps, 1);
  EXPECT_NEAR(m.thrust_saturated_fraction, 0.2, 1e-12);
  EXPECT_EQ(m.command_violations, 1);
  EXPECT_FALSE(m.settling_time_s.has_value());
}

TEST(Metrics, StepOvershootAndSettling) {
  RunLog log;
  log.rotor_count = 6;
  // x(t) = 1 - exp(-2 t) (cos 4t + 0.5 sin 4t) after the step: underdamped, overshoots.
  for (int k = 0; k <= 1000; ++k) {
    const double t = 0.005 * k;
    const double s = t - 1.0;
    const double x = s < 0 ? 0.0 : 1.0 - std::exp(-2 * s) * (std::cos(4 * s) + 0.5 * std::sin(4 * s));
    log.rows.push_back(row(t, Vec3(x, 0, 1), Vec3(s < 0 ? 0 : 1, 0, 1)));
  }
  MetricsSpec spec;
  StepSpec step;
  step.t_s = 1.0;
  step.from_W = Vec3(0, 0, 1);
  step.to_W = Vec3(1, 0, 1);
  spec.step = step;
  const Metrics m = computeMetrics(log, spec, 0.0, 6.13);
  // Peak at tan(4s) = 4 ... exactly: first maximum at s = pi/4, overshoot e^{-pi/2} * 1.118.
  double peak = 0.0, last_out = 0.0;
  for (const LogRow& r : log.rows) {
    peak = std::max(peak, r.p_W.x() - 1.0);
    if (r.t_s >= 1.0 && std::abs(r.p_W.x() - 1.0) > 0.02) last_out = r.t_s;
  }
  ASSERT_TRUE(m.overshoot_fraction.has_value());
  EXPECT_NEAR(*m.overshoot_fraction, peak, 1e-12);
  EXPECT_GT(peak, 0.15);
  EXPECT_NEAR(*m.settling_time_s, last_out + 0.005 - 1.0, 1e-9);
}

TEST(Metrics, QuantileAndTable) {
  EXPECT_DOUBLE_EQ(quantile({3.0, 1.0, 2.0}, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(quantile({}, 0.5), 0.0);
  EXPECT_DOUBLE_EQ(quantile({1.0, 2.0}, 0.25), 1.25);
  Metrics m;
  m.crashed = true;
  m.overshoot_fraction = 0.05;
  const auto t = metricsTable(m);
  auto find = [&](const std::string& n) {
    for (const auto& [k, v] : t)
      if (k == n) return v;
    return -1.0;
  };
  for (const char* name :
       {"altitude_loss_m", "recovery_time_s", "rms_position_error_m", "max_position_error_m",
        "rms_heading_error_rad", "crashed", "solve_time_us.median", "solve_time_us.p99",
        "solve_time_us.max", "qp_iterations.median", "qp_iterations.max", "relaxed_steps",
        "thrust_saturated_fraction"}) {
    bool found = false;
    for (const auto& kv : t) found |= kv.first == name;
    EXPECT_TRUE(found) << name;
  }
  EXPECT_DOUBLE_EQ(find("crashed"), 1.0);
  EXPECT_DOUBLE_EQ(find("overshoot_fraction"), 0.05);
  EXPECT_DOUBLE_EQ(find("settling_time_s"), -1.0);  // absent
}

}  // namespace
}  // namespace so3nmpc
