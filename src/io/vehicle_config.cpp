#include "so3nmpc/io/vehicle_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "yaml_reader.hpp"

namespace so3nmpc {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

const std::vector<std::string> kTopLevelKeys = {
    "name",
    "mass_kg",
    "inertia_kgm2",
    "arm_length_m",
    "rotors",
    "thrust_constant_N_s2_per_rad2",
    "moment_constant_m",
    "f_min_N",
    "rotor_speed_min_rad_s",
    "f_max_N",
    "rotor_speed_max_rad_s",
    "body_rate_max_deg_s",
    "body_rate_max_rad_s",
    "motor_tau_up_s",
    "motor_tau_down_s",
    "rotor_drag_coefficient_N_s2_per_rad_m",
};
const std::vector<std::string> kAngleRotorKeys = {"angle_deg", "spin"};
const std::vector<std::string> kExplicitRotorKeys = {"x_m", "y_m", "z_m", "spin"};

std::string formatNumber(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

using detail::indexed;
using detail::join;
using detail::listOf;
using detail::Reader;
using detail::show;

Spin parseSpin(const Reader& rd, const YAML::Node& n, const std::string& field) {
  if (n.IsScalar() && n.Scalar() == "ccw") return Spin::kCcw;
  if (n.IsScalar() && n.Scalar() == "cw") return Spin::kCw;
  rd.fail(n, field, "expected ccw or cw (seen from above), got " + show(n));
}

/// [Jxx, Jyy, Jzz] (principal axes along B) or the full symmetric 3 x 3 matrix as rows.
Mat3 parseInertia(const Reader& rd, const YAML::Node& n) {
  const std::string field = "inertia_kgm2";
  const std::string what = "[Jxx, Jyy, Jzz] or three rows [[Jxx, Jxy, Jxz], [..], [..]]";
  if (!n.IsSequence() || n.size() != 3) rd.fail(n, field, "expected " + what + ", got " + show(n));
  Mat3 J = Mat3::Zero();
  if (n[0].IsSequence()) {
    for (std::size_t r = 0; r < 3; ++r) {
      const std::string row = indexed(field, r);
      rd.requireSequence(n[r], row, 3, "a row of three numbers");
      for (std::size_t c = 0; c < 3; ++c)
        J(static_cast<int>(r), static_cast<int>(c)) = rd.number(n[r][c], indexed(row, c));
    }
    const double tol = 1e-12 * J.cwiseAbs().maxCoeff();
    for (std::size_t r = 0; r < 3; ++r) {
      for (std::size_t c = r + 1; c < 3; ++c) {
        const double upper = J(static_cast<int>(r), static_cast<int>(c));
        const double lower = J(static_cast<int>(c), static_cast<int>(r));
        if (std::abs(upper - lower) > tol)
          rd.fail(n[c][r], indexed(indexed(field, c), r),
                  "inertia must be symmetric: " + formatNumber(lower) + " differs from " +
                      indexed(indexed(field, r), c) + " = " + formatNumber(upper));
      }
    }
  } else {
    for (std::size_t i = 0; i < 3; ++i)
      J(static_cast<int>(i), static_cast<int>(i)) = rd.positive(n[i], indexed(field, i));
  }
  return J;
}

std::vector<RotorParams> parseRotors(const Reader& rd, const YAML::Node& root) {
  const YAML::Node list = rd.required(root, "", "rotors");
  if (!list.IsSequence() || list.size() == 0)
    rd.fail(list, "rotors",
            "expected a list of rotors such as {angle_deg: 30, spin: ccw} or "
            "{x_m: 0.13, y_m: -0.22, spin: ccw}, got " +
                show(list));
  const std::size_t n = list.size();
  if (n < 4 || n > static_cast<std::size_t>(kMaxRotors))
    rd.fail(list, "rotors",
            "need 4 to " + std::to_string(kMaxRotors) + " rotors, got " + std::to_string(n));

  const bool by_angle = list[0].IsMap() && list[0]["angle_deg"].IsDefined();
  std::vector<double> angles_rad;
  std::vector<Spin> spins;
  std::vector<RotorParams> rotors;
  for (std::size_t i = 0; i < n; ++i) {
    const YAML::Node r = list[i];
    const std::string path = indexed("rotors", i);
    if (!r.IsMap())
      rd.fail(r, path, "expected a map such as {angle_deg: 30, spin: ccw}, got " + show(r));
    const bool this_by_angle = r["angle_deg"].IsDefined();
    if (this_by_angle != by_angle)
      rd.fail(r, path,
              std::string("every rotor must use the same form; rotors[0] gives ") +
                  (by_angle ? "angle_deg" : "x_m/y_m") + " but this one does not");
    const Spin spin = parseSpin(rd, rd.required(r, path, "spin"), join(path, "spin"));
    if (by_angle) {
      rd.checkMap(r, path, kAngleRotorKeys);
      angles_rad.push_back(rd.number(r["angle_deg"], join(path, "angle_deg")) * kDegToRad);
      spins.push_back(spin);
    } else {
      rd.checkMap(r, path, kExplicitRotorKeys);
      RotorParams p;
      p.position_B.x() = rd.number(rd.required(r, path, "x_m"), join(path, "x_m"));
      p.position_B.y() = rd.number(rd.required(r, path, "y_m"), join(path, "y_m"));
      p.position_B.z() = r["z_m"].IsDefined() ? rd.number(r["z_m"], join(path, "z_m")) : 0.0;
      p.spin = spin;
      rotors.push_back(p);
    }
  }

  const YAML::Node arm = root["arm_length_m"];
  if (by_angle) {
    if (!arm.IsDefined())
      rd.fail(root, "arm_length_m", "missing required key: rotors are given by angle_deg");
    rotors = circularRotors(rd.positive(arm, "arm_length_m"), angles_rad, spins);
  } else if (arm.IsDefined()) {
    rd.fail(arm, "arm_length_m",
            "only used with rotors given by angle_deg; these rotors give x_m/y_m");
  }

  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < i; ++j)
      if ((rotors[i].position_B - rotors[j].position_B).norm() < 1e-6)
        rd.fail(list[i], indexed("rotors", i),
                "same hub position as " + indexed("rotors", j) + " (a copy-paste error?)");
  return rotors;
}

/// A positive scalar for all axes, or [x, y, z], scaled by `to_rad_s`.
Vec3 parseBodyRateMax(const Reader& rd, const YAML::Node& n, const std::string& field,
                      double to_rad_s) {
  if (n.IsSequence()) {
    rd.requireSequence(n, field, 3, "one number for every axis or a list [x, y, z]");
    Vec3 w;
    for (std::size_t i = 0; i < 3; ++i)
      w(static_cast<int>(i)) = rd.positive(n[i], indexed(field, i)) * to_rad_s;
    return w;
  }
  return Vec3::Constant(rd.positive(n, field) * to_rad_s);
}

/// validate() starts every message with the VehicleParams field it rejects; the loader has
/// already range-checked each single key, so what reaches here is inertia_kgm2, rotors or
/// f_max_N, spelt as in the YAML. Splits "f_max_N: 6 rotors ..." into field and problem.
std::pair<std::string, std::string> splitValidateMessage(const std::string& msg) {
  std::size_t n = 0;
  while (n < msg.size() && (std::isalnum(static_cast<unsigned char>(msg[n])) || msg[n] == '_' ||
                            msg[n] == '[' || msg[n] == ']' || msg[n] == '.'))
    ++n;
  std::string field = msg.substr(0, n);
  const std::size_t pos = field.find(".position_B");
  if (pos != std::string::npos) field.erase(pos);
  std::size_t rest = n;
  while (rest < msg.size() && (msg[rest] == ':' || msg[rest] == ' ')) ++rest;
  return {field, msg.substr(rest)};
}

VehicleParams parseRoot(const Reader& rd, const YAML::Node& root) {
  if (!root.IsDefined() || root.IsNull())
    rd.fail(root, "", "the document is empty; expected the vehicle keys (see firefly.yaml)");
  rd.checkMap(root, "", kTopLevelKeys);

  VehicleParams p;
  if (root["name"].IsDefined()) {
    const YAML::Node n = root["name"];
    if (!n.IsScalar() || n.Scalar().empty()) rd.fail(n, "name", "expected a name, got " + show(n));
    p.name = n.Scalar();
  } else {
    p.name = std::filesystem::path(rd.source()).stem().string();
  }
  p.mass_kg = rd.positive(rd.required(root, "", "mass_kg"), "mass_kg");
  p.inertia_kgm2 = parseInertia(rd, rd.required(root, "", "inertia_kgm2"));
  p.rotors = parseRotors(rd, root);

  const std::string k_key = "thrust_constant_N_s2_per_rad2";
  p.thrust_constant = rd.positive(rd.required(root, "", k_key), k_key);
  // Rotor drag torque is the only yaw actuation: zero would leave yaw uncontrollable.
  p.moment_constant_m = rd.positive(rd.required(root, "", "moment_constant_m"), "moment_constant_m");

  std::string f_max_key = "f_max_N";
  if (rd.oneOf(root, "", "f_max_N", "rotor_speed_max_rad_s", true) == 0) {
    p.f_max_N = rd.positive(root["f_max_N"], "f_max_N");
  } else {
    f_max_key = "rotor_speed_max_rad_s";
    const double w = rd.positive(root[f_max_key], f_max_key);
    p.f_max_N = p.thrust_constant * w * w;
  }
  switch (rd.oneOf(root, "", "f_min_N", "rotor_speed_min_rad_s", false)) {
    case 0: p.f_min_N = rd.nonNegative(root["f_min_N"], "f_min_N"); break;
    case 1: {
      const double w = rd.nonNegative(root["rotor_speed_min_rad_s"], "rotor_speed_min_rad_s");
      p.f_min_N = p.thrust_constant * w * w;
      break;
    }
    default: p.f_min_N = 0.0;
  }
  if (!(p.f_max_N > p.f_min_N))
    rd.fail(root[f_max_key], f_max_key,
            "maximum thrust " + formatNumber(p.f_max_N) + " N must exceed the minimum " +
                formatNumber(p.f_min_N) + " N");

  if (rd.oneOf(root, "", "body_rate_max_deg_s", "body_rate_max_rad_s", true) == 0)
    p.omega_max_rad_s =
        parseBodyRateMax(rd, root["body_rate_max_deg_s"], "body_rate_max_deg_s", kDegToRad);
  else
    p.omega_max_rad_s =
        parseBodyRateMax(rd, root["body_rate_max_rad_s"], "body_rate_max_rad_s", 1.0);

  p.motor_tau_up_s = rd.optionalNonNegative(root, "motor_tau_up_s", 0.0);
  p.motor_tau_down_s = rd.optionalNonNegative(root, "motor_tau_down_s", 0.0);
  p.rotor_drag_coefficient =
      rd.optionalNonNegative(root, "rotor_drag_coefficient_N_s2_per_rad_m", 0.0);

  // Cross-field checks (positive-definite inertia, enough lift, a rank-4 allocation).
  const std::string err = validate(p);
  if (!err.empty()) {
    auto [field, problem] = splitValidateMessage(err);
    if (field == "f_max_N") field = f_max_key;  // f_max may have come from the rotor speed
    const std::string top = field.substr(0, field.find_first_of("[."));
    rd.fail(root[top].IsDefined() ? root[top] : root, field, problem);
  }
  return p;
}

}  // namespace

VehicleParams parseVehicleConfig(const std::string& yaml_text, const std::string& source_name) {
  const Reader rd(source_name);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::ParserException& e) {
    throw ConfigError(source_name, "", "YAML syntax error: " + e.msg, e.mark.line + 1);
  }
  try {
    return parseRoot(rd, root);
  } catch (const YAML::Exception& e) {
    // A shape the checks above did not anticipate; still report it as a config problem.
    throw ConfigError(source_name, "", std::string("unreadable vehicle description: ") + e.what());
  }
}

VehicleParams loadVehicleConfig(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw ConfigError(path, "", "no such file (or not a regular file)");
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  return parseVehicleConfig(text.str(), path);
}

}  // namespace so3nmpc
