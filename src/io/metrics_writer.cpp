#include "so3nmpc/io/metrics_writer.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace so3nmpc {

namespace {

nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

std::string metricsToJson(const RunResult& r, const ScenarioOptions& options) {
  const Metrics& m = r.metrics;
  nlohmann::ordered_json j;
  j["scenario"] = r.scenario;
  j["controller"] = r.controller;
  j["vehicle"] = r.vehicle;
  j["seed"] = options.seed;
  j["noise"] = options.noise;
  j["delay_ms"] = options.delay_s * 1e3;
  j["f_min_N"] = r.f_min_N;
  j["f_max_N"] = r.f_max_N;
  j["duration_s"] = number(m.duration_s);
  j["steps"] = m.steps;
  j["plant_steps"] = r.plant_steps;
  j["stopped_early"] = r.stopped_early;
  j["wall_time_s"] = number(r.wall_time_s);
  j["altitude_loss_m"] = number(m.altitude_loss_m);
  j["recovery_time_s"] = number(m.recovery_time_s);
  j["rms_position_error_m"] = number(m.rms_position_error_m);
  j["max_position_error_m"] = number(m.max_position_error_m);
  j["rms_heading_error_rad"] = number(m.rms_heading_error_rad);
  j["crashed"] = m.crashed;
  j["solve_time_us"] = {{"median", number(m.solve_time_us.median)},
                        {"p99", number(m.solve_time_us.p99)},
                        {"max", number(m.solve_time_us.max)}};
  j["qp_iterations"] = {{"median", number(m.qp_iterations.median)},
                        {"max", m.qp_iterations.max}};
  j["relaxed_steps"] = m.relaxed_steps;
  j["failed_steps"] = m.failed_steps;
  j["thrust_saturated_fraction"] = number(m.thrust_saturated_fraction);
  j["command_violations"] = m.command_violations;
  if (m.settling_time_s) j["settling_time_s"] = number(*m.settling_time_s);
  if (m.overshoot_fraction) j["overshoot_fraction"] = number(*m.overshoot_fraction);
  if (r.detected_rotor >= 0) {
    j["detected_rotor"] = r.detected_rotor;
    j["detection_time_s"] = number(r.detection_time_s);
  }
  return j.dump(2) + "\n";
}

void writeMetricsJson(const RunResult& result, const ScenarioOptions& options,
                      const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write metrics '" + path + "'");
  f << metricsToJson(result, options);
  f.close();
  if (!f) throw std::runtime_error("error while writing metrics '" + path + "'");
}

}  // namespace so3nmpc
