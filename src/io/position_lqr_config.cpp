#include "so3nmpc/io/position_lqr_config.hpp"

#include <yaml-cpp/yaml.h>

#include <limits>
#include <string>

#include "yaml_reader.hpp"

namespace so3nmpc {
namespace {

using detail::ifPresent;
using detail::kDeg;
using detail::Reader;

void readAxis(const Reader& rd, const YAML::Node& n, const std::string& path, AxisLqrWeights* w) {
  rd.checkMap(n, path, {"q_int", "q_pos", "q_vel", "r"});
  ifPresent(n, path, "q_int", [&](auto& v, auto& f) { w->q_int = rd.number(v, f); });
  ifPresent(n, path, "q_pos", [&](auto& v, auto& f) { w->q_pos = rd.number(v, f); });
  ifPresent(n, path, "q_vel", [&](auto& v, auto& f) { w->q_vel = rd.number(v, f); });
  ifPresent(n, path, "r", [&](auto& v, auto& f) { w->r = rd.number(v, f); });
}

}  // namespace

PositionLqrSettings parsePositionLqrConfig(const std::string& yaml_text,
                                           const std::string& source_name) {
  const Reader rd(source_name);
  const YAML::Node root = detail::loadYaml(yaml_text, source_name);
  PositionLqrSettings s;
  if (root.IsNull()) return s;
  rd.checkMap(root, "",
              {"xy", "z", "max_tilt_deg", "thrust_margin", "min_thrust_fraction",
               "max_integral_accel_m_s2", "integral_band_m", "max_dt_s", "max_position_error_m",
               "max_feedback_tilt_deg", "max_braking_tilt_deg", "return_speed_m_s",
               "return_gain_per_s", "return_jerk_m_s3", "rotor_drag_feedforward",
               "far_return_start_m", "far_return_full_m", "far_return_tilt_deg",
               "far_return_speed_m_s", "braking_thrust_floor"});
  ifPresent(root, "", "xy", [&](auto& v, auto& f) { readAxis(rd, v, f, &s.xy); });
  ifPresent(root, "", "z", [&](auto& v, auto& f) { readAxis(rd, v, f, &s.z); });
  ifPresent(root, "", "max_tilt_deg",
            [&](auto& v, auto& f) { s.max_tilt_rad = rd.number(v, f) * kDeg; });
  ifPresent(root, "", "thrust_margin",
            [&](auto& v, auto& f) { s.thrust_margin = rd.number(v, f); });
  ifPresent(root, "", "min_thrust_fraction",
            [&](auto& v, auto& f) { s.min_thrust_fraction = rd.number(v, f); });
  ifPresent(root, "", "max_integral_accel_m_s2",
            [&](auto& v, auto& f) { s.max_integral_accel_m_s2 = rd.number(v, f); });
  ifPresent(root, "", "integral_band_m",
            [&](auto& v, auto& f) { s.integral_band_m = rd.numberOrInfinity(v, f); });
  ifPresent(root, "", "max_dt_s", [&](auto& v, auto& f) { s.max_dt_s = rd.number(v, f); });
  ifPresent(root, "", "max_position_error_m",
            [&](auto& v, auto& f) { s.max_position_error_m = rd.numberOrInfinity(v, f); });
  ifPresent(root, "", "max_braking_tilt_deg",
            [&](auto& v, auto& f) { s.max_braking_tilt_rad = rd.number(v, f) * kDeg; });
  ifPresent(root, "", "return_speed_m_s",
            [&](auto& v, auto& f) { s.return_speed_m_s = rd.number(v, f); });
  ifPresent(root, "", "return_gain_per_s",
            [&](auto& v, auto& f) { s.return_gain_per_s = rd.number(v, f); });
  ifPresent(root, "", "return_jerk_m_s3",
            [&](auto& v, auto& f) { s.return_jerk_m_s3 = rd.number(v, f); });
  ifPresent(root, "", "max_feedback_tilt_deg",
            [&](auto& v, auto& f) { s.max_feedback_tilt_rad = rd.number(v, f) * kDeg; });
  ifPresent(root, "", "rotor_drag_feedforward",
            [&](auto& v, auto& f) { s.rotor_drag_feedforward = rd.boolean(v, f); });
  ifPresent(root, "", "far_return_start_m",
            [&](auto& v, auto& f) { s.far_return.start_m = rd.numberOrInfinity(v, f); });
  ifPresent(root, "", "far_return_full_m",
            [&](auto& v, auto& f) { s.far_return.full_m = rd.numberOrInfinity(v, f); });
  ifPresent(root, "", "far_return_tilt_deg",
            [&](auto& v, auto& f) { s.far_return_tilt_rad = rd.number(v, f) * kDeg; });
  ifPresent(root, "", "far_return_speed_m_s",
            [&](auto& v, auto& f) { s.far_return_speed_m_s = rd.number(v, f); });
  ifPresent(root, "", "braking_thrust_floor",
            [&](auto& v, auto& f) { s.braking_thrust_floor = rd.number(v, f); });
  const std::string err = validate(s);
  if (!err.empty()) {
    detail::failValidation(rd, root, err,
                           {{"max_tilt_rad", "max_tilt_deg"},
                            {"max_feedback_tilt_rad", "max_feedback_tilt_deg"},
                            {"max_braking_tilt_rad", "max_braking_tilt_deg"},
                            {"far_return_tilt_rad", "far_return_tilt_deg"}});
  }
  return s;
}

PositionLqrSettings loadPositionLqrConfig(const std::string& path) {
  return parsePositionLqrConfig(detail::readConfigFile(path), path);
}

}  // namespace so3nmpc
