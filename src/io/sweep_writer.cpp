#include "so3nmpc/io/sweep_writer.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "text_file.hpp"

namespace so3nmpc {

namespace {

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::string num(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

std::string sweepMetricsToJson(const SweepResult& r, const ScenarioOptions& options) {
  nlohmann::ordered_json j;
  j["scenario"] = kAttitudeSweepName;
  j["controller"] = r.controller;
  j["vehicle"] = r.vehicle;
  j["seed"] = r.seed;
  j["noise"] = options.noise;
  j["delay_ms"] = options.delay_s * 1e3;
  const AttitudeSweepSettings& s = r.settings;
  j["settings"] = {{"random_cases", s.random_cases},
                   {"include_half_turns", s.include_half_turns},
                   {"hover_m", {s.hover_W.x(), s.hover_W.y(), s.hover_W.z()}},
                   {"rate_fraction", s.rate_fraction},
                   {"event_time_s", s.event_time_s},
                   {"recovery_window_s", s.recovery_window_s},
                   {"final_position_tolerance_m", s.final_position_tolerance_m},
                   {"final_speed_tolerance_m_s", s.final_speed_tolerance_m_s}};
  j["total_steps"] = r.total_steps;
  j["wall_time_s"] = number(r.wall_time_s);
  for (const auto& [name, value] : sweepMetricsTable(r)) {
    // Counts as integers and the crash flag as a boolean, as in a single run's metrics.json.
    nlohmann::ordered_json v = number(value);
    if (name == "crashed") {
      v = value != 0.0;
    } else if (name == "cases" || name == "successes" || name == "relaxed_steps" ||
               name == "failed_steps" || name == "command_violations" ||
               name == "qp_iterations.max") {
      v = static_cast<long long>(std::llround(value));
    }
    const std::size_t dot = name.find('.');
    if (dot == std::string::npos) {
      j[name] = v;
    } else {
      j[name.substr(0, dot)][name.substr(dot + 1)] = v;
    }
  }
  nlohmann::ordered_json failures = nlohmann::ordered_json::array();
  for (const SweepCaseResult& c : r.cases) {
    if (c.success) continue;
    failures.push_back(
        {{"index", c.initial.index}, {"kind", c.initial.kind}, {"reason", c.failure}});
  }
  j["failures"] = failures;
  return j.dump(2) + "\n";
}

void writeSweepMetricsJson(const SweepResult& r, const ScenarioOptions& options,
                           const std::string& path) {
  detail::writeTextFile(path, sweepMetricsToJson(r, options), "sweep metrics");
}

std::string sweepCsv(const SweepResult& r) {
  std::string out =
      "index,kind,q_w,q_x,q_y,q_z,tilt_deg,omega_x_rad_s,omega_y_rad_s,omega_z_rad_s,success,"
      "altitude_loss_m,recovery_time_s,max_position_error_m,final_position_error_m,"
      "final_speed_m_s,crashed,solve_time_us_max,failure\n";
  for (const SweepCaseResult& c : r.cases) {
    Eigen::Quaterniond q(c.initial.R_WB);
    q.normalize();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const double tilt = std::acos(std::max(-1.0, std::min(1.0, c.initial.R_WB(2, 2))));
    const Metrics& m = c.metrics;
    const std::string fields[] = {
        std::to_string(c.initial.index), c.initial.kind, num(q.w()), num(q.x()), num(q.y()),
        num(q.z()), num(tilt * 180.0 / M_PI), num(c.initial.omega_B.x()),
        num(c.initial.omega_B.y()), num(c.initial.omega_B.z()), c.success ? "1" : "0",
        num(m.altitude_loss_m), num(m.recovery_time_s), num(m.max_position_error_m),
        num(c.final_position_error_m), num(c.final_speed_m_s), m.crashed ? "1" : "0",
        num(m.solve_time_us.max)};
    for (const std::string& f : fields) out += f + ",";
    // The reason is free text: quote it, doubling any quote, as RFC 4180 does.
    std::string reason;
    for (char ch : c.failure) reason += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    out += "\"" + reason + "\"\n";
  }
  return out;
}

void writeSweepCsv(const SweepResult& r, const std::string& path) {
  detail::writeTextFile(path, sweepCsv(r), "sweep table");
}

}  // namespace so3nmpc
