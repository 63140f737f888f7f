#include "so3nmpc/scenario/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

namespace {

bool finiteRow(const LogRow& r) {
  return r.p_W.allFinite() && r.v_W.allFinite() && r.R_WB.allFinite() && r.omega_B.allFinite();
}

double tilt(const Mat3& R) { return std::acos(std::clamp(R(2, 2), -1.0, 1.0)); }

}  // namespace

Metrics computeMetrics(const RunLog& log, const MetricsSpec& spec, double f_min_N,
                       double f_max_N) {
  Metrics m;
  const std::vector<LogRow>& rows = log.rows;
  m.steps = static_cast<int>(rows.size());
  if (rows.empty()) return m;
  m.duration_s = rows.back().t_s - rows.front().t_s;

  double sum_e2 = 0.0, sum_h2 = 0.0;
  std::vector<double> times, iterations;
  times.reserve(rows.size());
  iterations.reserve(rows.size());
  const double sat_tol = 1e-6 * std::max(1.0, f_max_N);
  int saturated = 0;
  for (const LogRow& r : rows) {
    if (!finiteRow(r) || r.p_W.z() < 0.0) m.crashed = true;
    const double e = (r.p_W - r.p_ref_W).norm();
    sum_e2 += e * e;
    if (std::isfinite(e)) m.max_position_error_m = std::max(m.max_position_error_m, e);
    const double h = so3::wrapAngle(so3::heading(r.R_WB) - r.yaw_ref_rad);
    sum_h2 += h * h;
    times.push_back(r.compute_time_us);
    iterations.push_back(r.qp_iterations);
    m.qp_iterations.max = std::max(m.qp_iterations.max, r.qp_iterations);
    if (r.status == ControlStatus::kRelaxed) ++m.relaxed_steps;
    if (r.status == ControlStatus::kIterationLimit || r.status == ControlStatus::kFallback ||
        r.status == ControlStatus::kInvalidInput) {
      ++m.failed_steps;
    }
    if (!r.command_valid) ++m.command_violations;
    const RotorVec& f = r.thrust_cmd_N;
    if (f.size() > 0 &&
        ((f.array() <= f_min_N + sat_tol).any() || (f.array() >= f_max_N - sat_tol).any())) {
      ++saturated;
    }
  }
  const double n = static_cast<double>(rows.size());
  m.rms_position_error_m = std::sqrt(sum_e2 / n);
  m.rms_heading_error_rad = std::sqrt(sum_h2 / n);
  if (!std::isfinite(m.rms_position_error_m)) m.max_position_error_m = Metrics::kNaN;
  m.solve_time_us.median = quantile(times, 0.5);
  m.solve_time_us.p99 = quantile(times, 0.99);
  m.solve_time_us.max = *std::max_element(times.begin(), times.end());
  m.qp_iterations.median = quantile(iterations, 0.5);
  m.thrust_saturated_fraction = saturated / n;

  // From the evaluation start on: altitude loss and recovery.
  const auto first = std::find_if(rows.begin(), rows.end(), [&](const LogRow& r) {
    return r.t_s >= spec.evaluation_start_s - 1e-9;
  });
  if (first != rows.end()) {
    double z_min = first->p_W.z();
    for (auto it = first; it != rows.end(); ++it) z_min = std::min(z_min, it->p_W.z());
    m.altitude_loss_m = std::max(0.0, first->p_W.z() - z_min);
    if (!std::isfinite(m.altitude_loss_m)) m.altitude_loss_m = Metrics::kNaN;
    // Walk back from the end while the recovered condition holds.
    auto recovered_from = rows.end();
    for (auto it = rows.end(); it != first;) {
      --it;
      const bool ok = finiteRow(*it) && tilt(it->R_WB) < spec.recovery_tilt_rad &&
                      it->omega_B.norm() < spec.recovery_rate_rad_s;
      if (!ok) break;
      recovered_from = it;
    }
    if (recovered_from != rows.end() && !m.crashed) {
      m.recovery_time_s = recovered_from->t_s - first->t_s;
    }
  }

  if (spec.step) {
    const StepSpec& s = *spec.step;
    const Vec3 delta = s.to_W - s.from_W;
    const double size = delta.norm();
    double overshoot = 0.0;
    double settled_at = Metrics::kNaN;
    bool inside = false;
    for (const LogRow& r : rows) {
      if (r.t_s < s.t_s - 1e-9) continue;
      if (size > 0.0) {
        const double travel = (r.p_W - s.from_W).dot(delta) / size;
        overshoot = std::max(overshoot, (travel - size) / size);
      }
      const bool in_band = (r.p_W - s.to_W).norm() <= s.settling_band_fraction * size;
      if (in_band && !inside) settled_at = r.t_s - s.t_s;
      inside = in_band;
    }
    m.overshoot_fraction = overshoot;
    m.settling_time_s = inside ? settled_at : Metrics::kNaN;
  }
  return m;
}

std::vector<std::pair<std::string, double>> metricsTable(const Metrics& m) {
  std::vector<std::pair<std::string, double>> t = {
      {"altitude_loss_m", m.altitude_loss_m},
      {"recovery_time_s", m.recovery_time_s},
      {"rms_position_error_m", m.rms_position_error_m},
      {"max_position_error_m", m.max_position_error_m},
      {"rms_heading_error_rad", m.rms_heading_error_rad},
      {"crashed", m.crashed ? 1.0 : 0.0},
      {"solve_time_us.median", m.solve_time_us.median},
      {"solve_time_us.p99", m.solve_time_us.p99},
      {"solve_time_us.max", m.solve_time_us.max},
      {"qp_iterations.median", m.qp_iterations.median},
      {"qp_iterations.max", static_cast<double>(m.qp_iterations.max)},
      {"relaxed_steps", static_cast<double>(m.relaxed_steps)},
      {"failed_steps", static_cast<double>(m.failed_steps)},
      {"thrust_saturated_fraction", m.thrust_saturated_fraction},
      {"command_violations", static_cast<double>(m.command_violations)},
  };
  if (m.settling_time_s) t.emplace_back("settling_time_s", *m.settling_time_s);
  if (m.overshoot_fraction) t.emplace_back("overshoot_fraction", *m.overshoot_fraction);
  t.emplace_back("steps", static_cast<double>(m.steps));
  t.emplace_back("duration_s", m.duration_s);
  return t;
}

}  // namespace so3nmpc
