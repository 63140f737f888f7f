// The attitude sweep's cases are what the issue asks for (uniform on SO(3), rates within the
// limit, exact half-turns), one case's scenario starts from a 5 m hover, and the summary
// aggregates the cases the way sweep.hpp documents.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "so3nmpc/control/geometric_controller.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/scenario/sweep.hpp"

namespace so3nmpc {
namespace {

const Vec3 kRateLimit(17.0, 12.0, 6.0);  // distinct per axis, so a swapped axis shows

double valueOf(const std::vector<std::pair<std::string, double>>& t, const std::string& name) {
  for (const auto& [n, v] : t)
    if (n == name) return v;
  ADD_FAILURE() << "no metric " << name;
  return 0.0;
}

TEST(AttitudeSweepCases, HalfTurnsFirstAndExact) {
  AttitudeSweepSettings s;
  s.random_cases = 5;
  const std::vector<SweepCase> c = attitudeSweepCases(s, kRateLimit, 7);
  ASSERT_EQ(c.size(), 8u);
  const char* kinds[] = {"half_turn_x", "half_turn_y", "half_turn_diagonal"};
  const Vec3 axes[] = {Vec3::UnitX(), Vec3::UnitY(), Vec3(1, 1, 1).normalized()};
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(c[i].kind, kinds[i]);
    EXPECT_EQ(c[i].index, i);
    EXPECT_TRUE(so3::isRotation(c[i].R_WB, 1e-14));
    EXPECT_NEAR(so3::angle(c[i].R_WB), M_PI, 1e-7);
    EXPECT_NEAR((c[i].R_WB * axes[i] - axes[i]).norm(), 0.0, 1e-15);  // the axis is fixed
    EXPECT_TRUE(c[i].omega_B.isZero());
  }
  // The x and y half-turns are upside down; the diagonal one is tilted by acos(-1/3).
  EXPECT_DOUBLE_EQ(c[0].R_WB(2, 2), -1.0);
  EXPECT_DOUBLE_EQ(c[1].R_WB(2, 2), -1.0);
  EXPECT_NEAR(c[2].R_WB(2, 2), -1.0 / 3.0, 1e-15);
  for (int i = 3; i < 8; ++i) {
    EXPECT_EQ(c[i].kind, "random");
    EXPECT_EQ(c[i].index, i);
  }
  s.include_half_turns = false;
  EXPECT_EQ(attitudeSweepCases(s, kRateLimit, 7).size(), 5u);
}

TEST(AttitudeSweepCases, SameSeedSameCasesOtherSeedOthers) {
  AttitudeSweepSettings s;
  s.random_cases = 20;
  const auto a = attitudeSweepCases(s, kRateLimit, 3), b = attitudeSweepCases(s, kRateLimit, 3),
             d = attitudeSweepCases(s, kRateLimit, 4);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].R_WB, b[i].R_WB);
    EXPECT_EQ(a[i].omega_B, b[i].omega_B);
  }
  EXPECT_GT((a.back().R_WB - d.back().R_WB).norm(), 1e-3);
}

// Haar measure on SO(3): the rotation angle has density (1 - cos t) / pi on [0, pi], so
// P(angle <= t) = (t - sin t) / pi, and E[R] = 0. A rotation drawn uniformly on the sphere of
// axes and uniformly in angle would fail the first test (too many small angles).
TEST(AttitudeSweepCases, AttitudesAreUniformOnSO3) {
  AttitudeSweepSettings s;
  s.random_cases = 4000;
  s.include_half_turns = false;
  const auto c = attitudeSweepCases(s, kRateLimit, 11);
  std::vector<double> angles;
  Mat3 mean = Mat3::Zero();
  for (const SweepCase& k : c) {
    ASSERT_TRUE(so3::isRotation(k.R_WB, 1e-12));
    angles.push_back(so3::angle(k.R_WB));
    mean += k.R_WB / static_cast<double>(c.size());
  }
  std::sort(angles.begin(), angles.end());
  double ks = 0.0;  // Kolmogorov-Smirnov distance to the Haar angle distribution
  for (std::size_t i = 0; i < angles.size(); ++i) {
    const double F = (angles[i] - std::sin(angles[i])) / M_PI;
    ks = std::max({ks, std::abs(F - static_cast<double>(i) / angles.size()),
                   std::abs(F - static_cast<double>(i + 1) / angles.size())});
  }
  EXPECT_LT(ks, 1.63 / std::sqrt(static_cast<double>(angles.size())));  // 1 % level
  // Each entry of R has variance 1/3; the mean of 4000 has std 0.0091.
  EXPECT_LT(mean.cwiseAbs().maxCoeff(), 0.04) << mean;
}

TEST(AttitudeSweepCases, RatesFillTheEllipsoidOfTheRateLimit) {
  AttitudeSweepSettings s;
  s.random_cases = 4000;
  s.include_half_turns = false;
  const auto c = attitudeSweepCases(s, kRateLimit, 5);
  double max_r = 0.0, mean_r3 = 0.0;
  Vec3 max_abs = Vec3::Zero();
  for (const SweepCase& k : c) {
    const double r = k.omega_B.cwiseQuotient(kRateLimit).norm();
    EXPECT_LE(r, 1.0 + 1e-12);
    max_r = std::max(max_r, r);
    mean_r3 += r * r * r / c.size();
    max_abs = max_abs.cwiseMax(k.omega_B.cwiseAbs());
  }
  // Uniform in the ball: r^3 is uniform on [0, 1], so its mean is 1/2; rates reach the limit.
  EXPECT_NEAR(mean_r3, 0.5, 0.03);
  EXPECT_GT(max_r, 0.99);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(max_abs(i), kRateLimit(i));
    EXPECT_GT(max_abs(i), 0.9 * kRateLimit(i)) << "axis " << i;
  }
  s.rate_fraction = 0.0;
  for (const SweepCase& k : attitudeSweepCases(s, kRateLimit, 5)) EXPECT_TRUE(k.omega_B.isZero());
}

TEST(AttitudeSweepScenario, HoversAtFiveMetresThenSetsTheCase) {
  AttitudeSweepSettings s;
  s.random_cases = 1;
  const auto cases = attitudeSweepCases(s, kRateLimit, 1);
  const SweepCase& k = cases.back();
  const Scenario sc = attitudeSweepScenario(k, s);
  EXPECT_EQ(sc.name, "attitude_sweep");
  EXPECT_EQ(validate(sc), "");
  EXPECT_EQ(sc.initial_state.p_W, Vec3(0, 0, 5));
  EXPECT_TRUE(sc.initial_state.R_WB.isIdentity());
  ASSERT_EQ(sc.events.size(), 1u);
  EXPECT_EQ(sc.events[0].type, PlantEvent::Type::kSetAttitude);
  EXPECT_DOUBLE_EQ(sc.events[0].t_s, 0.5);
  EXPECT_EQ(sc.events[0].R_WB, k.R_WB);
  EXPECT_EQ(sc.events[0].omega_B, k.omega_B);
  EXPECT_DOUBLE_EQ(sc.metrics.evaluation_start_s, 0.5);
  EXPECT_DOUBLE_EQ(sc.duration_s, 0.5 + s.recovery_window_s);
  EXPECT_DOUBLE_EQ(sc.duration_s, 10.5);
  ScenarioOptions o;
  o.duration_s = 2.0;  // the window after the event
  EXPECT_DOUBLE_EQ(attitudeSweepScenario(k, s, o).duration_s, 2.5);
}

TEST(AttitudeSweepSettings, BadValuesAreNamed) {
  AttitudeSweepSettings s;
  s.random_cases = -1;
  EXPECT_NE(validate(s).find("random_cases"), std::string::npos);
  s = {};
  s.hover_W.z() = 0.0;
  EXPECT_NE(validate(s).find("hover_W"), std::string::npos);
  s = {};
  s.recovery_window_s = 0.0;
  EXPECT_NE(validate(s).find("recovery_window_s"), std::string::npos);
  s = {};
  s.random_cases = 0;
  s.include_half_turns = false;
  EXPECT_NE(validate(s).find("no case"), std::string::npos);
  EXPECT_THROW(attitudeSweepCases(s, kRateLimit, 1), std::invalid_argument);
}

// One case judged: a moderate tilt with some rate is recovered by the geometric controller; the
// same run fails a position tolerance nobody could meet, and says so.
TEST(RunSweepCase, JudgesRecoveryAndTheFinalHover) {
  const Vehicle v(fireflyParams());
  auto c = makeGeometricController(v);
  AttitudeSweepSettings s;
  s.recovery_window_s = 3.0;
  SweepCase k;
  k.kind = "random";
  k.R_WB = so3::exp(0.5 * Vec3(1.0, 0.5, 0.0).normalized());
  k.omega_B = Vec3(1.0, -1.0, 0.5);
  RunResult run;
  const SweepCaseResult ok = runSweepCase(k, s, {}, v, *c, &run);
  EXPECT_TRUE(ok.success) << ok.failure;
  EXPECT_TRUE(ok.failure.empty());
  EXPECT_LT(ok.final_position_error_m, 0.2);
  EXPECT_LT(ok.metrics.recovery_time_s, 1.5);
  EXPECT_GT(ok.metrics.altitude_loss_m, 0.0);
  EXPECT_EQ(static_cast<int>(run.log.rows.size()), static_cast<int>(std::lround(3.5 * 200)) + 1);

  AttitudeSweepSettings strict = s;
  strict.final_position_tolerance_m = 1e-9;
  const SweepCaseResult no = runSweepCase(k, strict, {}, v, *c);
  EXPECT_FALSE(no.success);
  EXPECT_NE(no.failure.find("final position error"), std::string::npos) << no.failure;
}

// The geometric law is singular at exactly 180 deg (e_R = 0 there): it falls from every
// half-turn, and the sweep must count that as failure, report it and keep a failed run's log.
TEST(RunAttitudeSweep, CountsFailuresReportsProgressAndKeepsTheWorstRun) {
  const Vehicle v(fireflyParams());
  auto c = makeGeometricController(v);
  AttitudeSweepSettings s;
  s.random_cases = 0;
  s.recovery_window_s = 3.0;
  int calls = 0;
  const SweepResult r = runAttitudeSweep(s, {}, v, *c, [&](int done, int total, int failed) {
    ++calls;
    EXPECT_EQ(done, calls);
    EXPECT_EQ(total, 3);
    EXPECT_EQ(failed, done);
  });
  EXPECT_EQ(calls, 3);
  ASSERT_EQ(r.cases.size(), 3u);
  EXPECT_EQ(r.successes, 0);
  EXPECT_DOUBLE_EQ(r.success_rate, 0.0);
  for (const SweepCaseResult& k : r.cases) {
    EXPECT_FALSE(k.success);
    EXPECT_NE(k.failure.find("crashed"), std::string::npos) << k.failure;
  }
  ASSERT_TRUE(r.worst_run.has_value());
  EXPECT_TRUE(r.worst_run->metrics.crashed);
  EXPECT_GT(r.total_steps, 0);
  EXPECT_EQ(r.controller, "geometric");
  const auto t = sweepMetricsTable(r);
  EXPECT_DOUBLE_EQ(valueOf(t, "success_rate"), 0.0);
  EXPECT_DOUBLE_EQ(valueOf(t, "crashed"), 1.0);
}

TEST(SweepMetricsTable, WorstCasesMediansPooledAndSums) {
  SweepResult r;
  auto add = [&](double loss, double rec, bool crashed, int relaxed, double sat, int steps) {
    SweepCaseResult c;
    c.metrics.altitude_loss_m = loss;
    c.metrics.recovery_time_s = rec;
    c.metrics.crashed = crashed;
    c.metrics.relaxed_steps = relaxed;
    c.metrics.thrust_saturated_fraction = sat;
    c.metrics.steps = steps;
    c.metrics.max_position_error_m = loss + 0.1;
    c.success = !crashed && std::isfinite(rec);
    r.successes += c.success ? 1 : 0;
    r.cases.push_back(c);
  };
  add(1.0, 0.8, false, 2, 0.5, 100);
  add(2.0, 1.2, false, 0, 0.0, 300);
  add(0.5, 0.6, false, 1, 1.0, 100);
  r.success_rate = 1.0;
  auto t = sweepMetricsTable(r);
  EXPECT_DOUBLE_EQ(valueOf(t, "success_rate"), 1.0);
  EXPECT_DOUBLE_EQ(valueOf(t, "cases"), 3.0);
  EXPECT_DOUBLE_EQ(valueOf(t, "altitude_loss_m"), 2.0);
  EXPECT_DOUBLE_EQ(valueOf(t, "altitude_loss_median_m"), 1.0);
  EXPECT_DOUBLE_EQ(valueOf(t, "recovery_time_s"), 1.2);
  EXPECT_DOUBLE_EQ(valueOf(t, "recovery_time_median_s"), 0.8);
  EXPECT_DOUBLE_EQ(valueOf(t, "max_position_error_m"), 2.1);
  EXPECT_DOUBLE_EQ(valueOf(t, "crashed"), 0.0);
  EXPECT_DOUBLE_EQ(valueOf(t, "relaxed_steps"), 3.0);
  EXPECT_DOUBLE_EQ(valueOf(t, "thrust_saturated_fraction"), (50.0 + 100.0) / 500.0);
  // One case that never recovered: the worst recovery time is undefined, the median is not.
  add(4.0, Metrics::kNaN, true, 0, 0.0, 10);
  r.success_rate = 0.75;
  t = sweepMetricsTable(r);
  EXPECT_TRUE(std::isnan(valueOf(t, "recovery_time_s")));
  EXPECT_DOUBLE_EQ(valueOf(t, "recovery_time_median_s"), 0.8);
  EXPECT_DOUBLE_EQ(valueOf(t, "crashed"), 1.0);
  EXPECT_DOUBLE_EQ(valueOf(t, "altitude_loss_m"), 4.0);
  EXPECT_DOUBLE_EQ(valueOf(t, "success_rate"), 0.75);
}

}  // namespace
}  // namespace so3nmpc
