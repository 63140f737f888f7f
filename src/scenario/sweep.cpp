// The attitude sweep: cases, one case's scenario, the batch run and its summary.
#include "so3nmpc/scenario/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

namespace {

/// Uniform doubles and normals from std::mt19937_64 by explicit formulas, so the cases for a
/// seed are the same with every standard library (the std:: distributions are not specified
/// bit for bit).
class CaseRandom {
 public:
  explicit CaseRandom(std::uint64_t seed) : gen_(seed) {}
  /// In [0, 1).
  double uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }
  double normal() {
    // Box-Muller; 1 - u is in (0, 1], so the log is finite.
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  std::mt19937_64 gen_;
};

/// Shoemake (1992): a unit quaternion with uniformly distributed u1, u2, u3 is uniform on S^3,
/// so its rotation is uniform (Haar) on SO(3).
Mat3 uniformRotation(CaseRandom& rng) {
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  const double x = a * std::sin(2.0 * M_PI * u2), y = a * std::cos(2.0 * M_PI * u2);
  const double z = b * std::sin(2.0 * M_PI * u3), w = b * std::cos(2.0 * M_PI * u3);
  Mat3 R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),  //
      2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),   //
      2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y);
  return so3::project(R);
}

/// Uniform in the unit ball: a uniform direction and a radius with density ~ r^2.
Vec3 uniformInBall(CaseRandom& rng) {
  Vec3 d(rng.normal(), rng.normal(), rng.normal());
  const double n = d.norm();
  if (!(n > 1e-12)) return Vec3::Zero();
  return std::cbrt(rng.uniform()) * d / n;
}

std::string bad(const char* field, double value, const char* expected) {
  std::ostringstream e;
  e << field << " must be " << expected << ", got " << value;
  return e.str();
}

double tiltOf(const Mat3& R) { return std::acos(std::clamp(R(2, 2), -1.0, 1.0)); }

}  // namespace

std::string validate(const AttitudeSweepSettings& s) {
  if (s.random_cases < 0) return bad("random_cases", s.random_cases, ">= 0");
  if (s.random_cases == 0 && !s.include_half_turns)
    return "random_cases is 0 and include_half_turns is off: the sweep has no case";
  if (!(s.hover_W.allFinite() && s.hover_W.z() > 0.0))
    return "hover_W must be finite with z > 0 (the hover altitude)";
  if (!(std::isfinite(s.rate_fraction) && s.rate_fraction >= 0.0))
    return bad("rate_fraction", s.rate_fraction, ">= 0");
  if (!(std::isfinite(s.event_time_s) && s.event_time_s >= 0.0))
    return bad("event_time_s", s.event_time_s, ">= 0");
  if (!(std::isfinite(s.recovery_window_s) && s.recovery_window_s > 0.0))
    return bad("recovery_window_s", s.recovery_window_s, "> 0");
  if (!(std::isfinite(s.final_position_tolerance_m) && s.final_position_tolerance_m > 0.0))
    return bad("final_position_tolerance_m", s.final_position_tolerance_m, "> 0");
  if (!(std::isfinite(s.final_speed_tolerance_m_s) && s.final_speed_tolerance_m_s > 0.0))
    return bad("final_speed_tolerance_m_s", s.final_speed_tolerance_m_s, "> 0");
  return {};
}

std::vector<SweepCase> attitudeSweepCases(const AttitudeSweepSettings& s,
                                          const Vec3& omega_max_rad_s, std::uint64_t seed) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("attitude_sweep: " + err);
  if (!(omega_max_rad_s.allFinite() && (omega_max_rad_s.array() > 0.0).all()))
    throw std::invalid_argument("attitude_sweep: omega_max_rad_s must be three positive numbers");
  std::vector<SweepCase> cases;
  cases.reserve(static_cast<std::size_t>(s.random_cases) + 3);
  if (s.include_half_turns) {
    const std::pair<const char*, Vec3> turns[] = {
        {"half_turn_x", Vec3::UnitX()},
        {"half_turn_y", Vec3::UnitY()},
        {"half_turn_diagonal", Vec3(1.0, 1.0, 1.0).normalized()},
    };
    for (const auto& [kind, axis] : turns) {
      SweepCase c;
      c.index = static_cast<int>(cases.size());
      c.kind = kind;
      // R = 2 a a^T - I: exactly a half-turn, exactly orthonormal up to rounding.
      c.R_WB = 2.0 * axis * axis.transpose() - Mat3::Identity();
      cases.push_back(c);
    }
  }
  CaseRandom rng(seed);
  for (int i = 0; i < s.random_cases; ++i) {
    SweepCase c;
    c.index = static_cast<int>(cases.size());
    c.kind = "random";
    c.R_WB = uniformRotation(rng);
    c.omega_B = s.rate_fraction * omega_max_rad_s.cwiseProduct(uniformInBall(rng));
    cases.push_back(c);
  }
  return cases;
}

Scenario attitudeSweepScenario(const SweepCase& c, const AttitudeSweepSettings& s,
                               const ScenarioOptions& options) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("attitude_sweep: " + err);
  Scenario sc;
  sc.name = kAttitudeSweepName;
  sc.description =
      "1000 attitudes uniform on SO(3) with rates up to the rate limit, plus exact half-turns "
      "about x, y and the diagonal, each from a 5 m hover, must return to level hover";
  sc.duration_s = s.event_time_s + s.recovery_window_s;
  sc.initial_state = hoverState(s.hover_W);
  const Vec3 p = s.hover_W;
  sc.make_reference = [p] { return std::make_unique<ConstantReference>(hoverReference(p)); };
  sc.events.push_back(PlantEvent::setAttitude(s.event_time_s, c.R_WB, c.omega_B));
  sc.metrics.evaluation_start_s = s.event_time_s;
  ScenarioOptions o = options;
  if (o.duration_s) o.duration_s = s.event_time_s + *o.duration_s;
  applyOptions(o, &sc);
  return sc;
}

Scenario makeAttitudeSweepScenario(const ScenarioOptions& options) {
  AttitudeSweepSettings s;
  s.random_cases = 0;
  const std::vector<SweepCase> cases = attitudeSweepCases(s, Vec3::Ones(), options.seed);
  return attitudeSweepScenario(cases.front(), s, options);
}

SweepCaseResult runSweepCase(const SweepCase& c, const AttitudeSweepSettings& s,
                             const ScenarioOptions& options, const Vehicle& model,
                             Controller& controller, RunResult* run_out) {
  const Scenario scenario = attitudeSweepScenario(c, s, options);
  RunResult run = runScenario(scenario, model, controller);
  SweepCaseResult r;
  r.initial = c;
  r.metrics = run.metrics;
  const LogRow& last = run.log.rows.back();
  r.final_position_error_m = (last.p_W - s.hover_W).norm();
  r.final_speed_m_s = last.v_W.norm();
  std::ostringstream why;
  if (r.metrics.crashed) {
    why << "crashed at t = " << last.t_s << " s";
  } else if (!std::isfinite(r.metrics.recovery_time_s)) {
    why << "not level and at rest at the end (tilt " << tiltOf(last.R_WB) * 180.0 / M_PI
        << " deg, |omega| " << last.omega_B.norm() << " rad/s)";
  } else if (!(r.final_position_error_m < s.final_position_tolerance_m)) {
    why << "final position error " << r.final_position_error_m << " m";
  } else if (!(r.final_speed_m_s < s.final_speed_tolerance_m_s)) {
    why << "final speed " << r.final_speed_m_s << " m/s";
  }
  r.failure = why.str();
  r.success = r.failure.empty();
  if (run_out) *run_out = std::move(run);
  return r;
}

SweepResult runAttitudeSweep(const AttitudeSweepSettings& s, const ScenarioOptions& options,
                             const Vehicle& model, Controller& controller,
                             const SweepProgress& progress) {
  const std::vector<SweepCase> cases =
      attitudeSweepCases(s, model.params().omega_max_rad_s, options.seed);
  SweepResult out;
  out.controller = controller.name();
  out.vehicle = model.params().name;
  out.settings = s;
  out.seed = options.seed;
  out.cases.reserve(cases.size());

  std::vector<double> times, iterations;
  double worst_recovery = -1.0;
  bool worst_failed = false;
  const auto wall_start = std::chrono::steady_clock::now();
  const int total = static_cast<int>(cases.size());
  RunResult run;
  for (const SweepCase& c : cases) {
    ScenarioOptions o = options;
    o.seed = options.seed + static_cast<std::uint64_t>(c.index);
    SweepCaseResult r = runSweepCase(c, s, o, model, controller, &run);
    if (r.success) ++out.successes;
    for (const LogRow& row : run.log.rows) {
      times.push_back(row.compute_time_us);
      iterations.push_back(row.qp_iterations);
      out.qp_iterations.max = std::max(out.qp_iterations.max, row.qp_iterations);
    }
    out.total_steps += static_cast<int>(run.log.rows.size());

    // Keep the most instructive log: the first failure, else the slowest recovery.
    const bool take = !worst_failed && (!r.success || r.metrics.recovery_time_s > worst_recovery);
    if (take) {
      worst_failed = !r.success;
      worst_recovery = r.success ? r.metrics.recovery_time_s : worst_recovery;
      out.worst_run = std::move(run);
    }
    out.cases.push_back(std::move(r));
    if (progress) {
      const int done = static_cast<int>(out.cases.size());
      progress(done, total, done - out.successes);
    }
  }
  out.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  out.success_rate = total > 0 ? static_cast<double>(out.successes) / total : 0.0;
  if (!times.empty()) {
    out.solve_time_us.median = quantile(times, 0.5);
    out.solve_time_us.p99 = quantile(times, 0.99);
    out.solve_time_us.max = *std::max_element(times.begin(), times.end());
    out.qp_iterations.median = quantile(iterations, 0.5);
  }
  return out;
}

std::vector<std::pair<std::string, double>> sweepMetricsTable(const SweepResult& r) {
  double loss_max = 0.0, recovery_max = 0.0, max_err = 0.0, saturated = 0.0;
  bool crashed = false, unrecovered = false;
  int relaxed = 0, failed = 0, violations = 0, steps = 0;
  std::vector<double> losses, recoveries;
  for (const SweepCaseResult& c : r.cases) {
    const Metrics& m = c.metrics;
    losses.push_back(m.altitude_loss_m);
    loss_max = std::max(loss_max, m.altitude_loss_m);
    if (std::isfinite(m.recovery_time_s)) {
      recoveries.push_back(m.recovery_time_s);
      recovery_max = std::max(recovery_max, m.recovery_time_s);
    } else {
      unrecovered = true;
    }
    max_err = std::max(max_err, m.max_position_error_m);
    crashed = crashed || m.crashed;
    relaxed += m.relaxed_steps;
    failed += m.failed_steps;
    violations += m.command_violations;
    saturated += m.thrust_saturated_fraction * m.steps;
    steps += m.steps;
  }
  const double nan = Metrics::kNaN;
  return {
      {"success_rate", r.success_rate},
      {"cases", static_cast<double>(r.cases.size())},
      {"successes", static_cast<double>(r.successes)},
      {"altitude_loss_m", r.cases.empty() ? nan : loss_max},
      {"altitude_loss_median_m", r.cases.empty() ? nan : quantile(losses, 0.5)},
      {"recovery_time_s", unrecovered || r.cases.empty() ? nan : recovery_max},
      {"recovery_time_median_s", recoveries.empty() ? nan : quantile(recoveries, 0.5)},
      {"max_position_error_m", max_err},
      {"crashed", crashed ? 1.0 : 0.0},
      {"solve_time_us.median", r.solve_time_us.median},
      {"solve_time_us.p99", r.solve_time_us.p99},
      {"solve_time_us.max", r.solve_time_us.max},
      {"qp_iterations.median", r.qp_iterations.median},
      {"qp_iterations.max", static_cast<double>(r.qp_iterations.max)},
      {"relaxed_steps", static_cast<double>(relaxed)},
      {"failed_steps", static_cast<double>(failed)},
      {"thrust_saturated_fraction", steps > 0 ? saturated / steps : 0.0},
      {"command_violations", static_cast<double>(violations)},
  };
}

}  // namespace so3nmpc
