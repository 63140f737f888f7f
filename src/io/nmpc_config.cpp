#include "so3nmpc/io/nmpc_config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

namespace so3nmpc {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string show(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "an empty value";
  if (n.IsScalar()) return (n.Tag() == "!" ? "the string '" : "'") + n.Scalar() + "'";
  YAML::Emitter e;
  e.SetSeqFormat(YAML::Flow);
  e.SetMapFormat(YAML::Flow);
  e << n;
  std::string s = e.c_str();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return (n.IsSequence() ? "the list " : "the map ") + s;
}

/// Typed access to one document; every failure is a ConfigError with field, value and line.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& field,
                         const std::string& problem) const {
    int line = 0;
    if (at.IsDefined()) {
      const YAML::Mark m = at.Mark();
      if (!m.is_null()) line = m.line + 1;
    }
    throw ConfigError(source_, field, problem, line);
  }

  /// `n` must be a map whose keys are all in `allowed`, each at most once.
  void checkMap(const YAML::Node& n, const std::string& field,
                const std::vector<std::string>& allowed) const {
    if (!n.IsMap()) fail(n, field, "expected a map of keys, got " + show(n));
    std::set<std::string> seen;
    for (const auto& kv : n) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string();
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(kv.first, join(field, key), "unknown key; allowed keys are: " + list);
      }
      if (!seen.insert(key).second) fail(kv.first, join(field, key), "duplicate key");
    }
  }

  double number(const YAML::Node& n, const std::string& field) const {
    double v = 0.0;
    if (!n.IsScalar() || n.Tag() == "!" || !YAML::convert<double>::decode(n, v)) {
      fail(n, field, "expected a number, got " + show(n));
    }
    if (!std::isfinite(v)) fail(n, field, "must be a finite number, got " + show(n));
    return v;
  }

  int integer(const YAML::Node& n, const std::string& field) const {
    const double v = number(n, field);
    if (v != std::floor(v) || std::abs(v) > 1e9) {
      fail(n, field, "expected a whole number, got " + show(n));
    }
    return static_cast<int>(v);
  }

  bool boolean(const YAML::Node& n, const std::string& field) const {
    if (n.IsScalar() && n.Tag() != "!" && (n.Scalar() == "true" || n.Scalar() == "false")) {
      return n.Scalar() == "true";
    }
    fail(n, field, "expected true or false, got " + show(n));
  }

  /// One of `names` (a plain scalar); returns its index.
  int choice(const YAML::Node& n, const std::string& field,
             const std::vector<std::string>& names) const {
    if (n.IsScalar()) {
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (n.Scalar() == names[i]) return static_cast<int>(i);
      }
    }
    std::string list;
    for (const std::string& a : names) list += (list.empty() ? "" : " or ") + a;
    fail(n, field, "expected " + list + ", got " + show(n));
  }

  Vec3 vec3(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence() || n.size() != 3) {
      fail(n, field, "expected a list of three numbers [x, y, z], got " + show(n));
    }
    Vec3 v;
    for (std::size_t i = 0; i < 3; ++i) {
      v(static_cast<int>(i)) = number(n[i], field + "[" + std::to_string(i) + "]");
    }
    return v;
  }

  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

/// Calls f(node, field) for map[key] when present.
template <class F>
void ifPresent(const YAML::Node& map, const std::string& path, const char* key, F&& f) {
  const YAML::Node n = map[key];
  const std::string field = join(path, key);
  if (n.IsDefined()) f(n, field);
}

void readPenalty(const Reader& rd, const YAML::Node& n, const std::string& path,
                 ocp::SoftPenalty* p) {
  rd.checkMap(n, path, {"l1", "l2"});
  ifPresent(n, path, "l1", [&](auto& v, auto& f) { p->l1 = rd.number(v, f); });
  ifPresent(n, path, "l2", [&](auto& v, auto& f) { p->l2 = rd.number(v, f); });
}

void readOcp(const Reader& rd, const YAML::Node& n, ocp::OcpSettings* s) {
  const std::string path = "ocp";
  rd.checkMap(n, path,
              {"num_intervals", "horizon_s", "weights", "omega_max_deg_s", "rate_constraints",
               "rate_penalty", "terminal_cone", "cone_angle_deg", "cone_penalty", "integrator",
               "state_space"});
  ifPresent(n, path, "num_intervals",
            [&](auto& v, auto& f) { s->num_intervals = rd.integer(v, f); });
  ifPresent(n, path, "horizon_s", [&](auto& v, auto& f) { s->horizon_s = rd.number(v, f); });
  ifPresent(n, path, "weights", [&](const YAML::Node& w, const std::string& wp) {
    rd.checkMap(w, wp, {"Q_R", "Q_omega", "Q_T", "R_U", "Q_R_terminal", "Q_omega_terminal"});
    ocp::OcpWeights& o = s->weights;
    ifPresent(w, wp, "Q_R", [&](auto& v, auto& f) { o.Q_R = rd.vec3(v, f); });
    ifPresent(w, wp, "Q_omega", [&](auto& v, auto& f) { o.Q_omega = rd.vec3(v, f); });
    ifPresent(w, wp, "Q_T", [&](auto& v, auto& f) { o.Q_T = rd.number(v, f); });
    ifPresent(w, wp, "R_U", [&](auto& v, auto& f) { o.R_U = rd.number(v, f); });
    ifPresent(w, wp, "Q_R_terminal", [&](auto& v, auto& f) { o.Q_R_terminal = rd.vec3(v, f); });
    ifPresent(w, wp, "Q_omega_terminal",
              [&](auto& v, auto& f) { o.Q_omega_terminal = rd.vec3(v, f); });
  });
  ifPresent(n, path, "omega_max_deg_s",
            [&](auto& v, auto& f) { s->omega_max_rad_s = rd.vec3(v, f) * kDeg; });
  ifPresent(n, path, "rate_constraints",
            [&](auto& v, auto& f) { s->rate_constraints = rd.boolean(v, f); });
  ifPresent(n, path, "rate_penalty",
            [&](auto& v, auto& f) { readPenalty(rd, v, f, &s->rate_penalty); });
  ifPresent(n, path, "terminal_cone",
            [&](auto& v, auto& f) { s->terminal_cone = rd.boolean(v, f); });
  ifPresent(n, path, "cone_angle_deg",
            [&](auto& v, auto& f) { s->cone_angle_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "cone_penalty",
            [&](auto& v, auto& f) { readPenalty(rd, v, f, &s->cone_penalty); });
  ifPresent(n, path, "integrator", [&](const YAML::Node& i, const std::string& ip) {
    rd.checkMap(i, ip, {"type", "exp", "substeps"});
    ifPresent(i, ip, "type", [&](auto& v, auto& f) {
      s->integrator.type = rd.choice(v, f, {"crouch_grossman3", "rk4"}) == 0
                               ? IntegratorType::kCrouchGrossman3
                               : IntegratorType::kRk4;
    });
    ifPresent(i, ip, "exp", [&](auto& v, auto& f) {
      s->integrator.exp = rd.choice(v, f, {"rodrigues", "truncated_series"}) == 0
                              ? ExpMethod::kRodrigues
                              : ExpMethod::kTruncatedSeries;
    });
    ifPresent(i, ip, "substeps",
              [&](auto& v, auto& f) { s->integrator.substeps = rd.integer(v, f); });
  });
  ifPresent(n, path, "state_space", [&](auto& v, auto& f) {
    s->state_space = rd.choice(v, f, {"euclidean", "tangent"}) == 0
                         ? ocp::StateSpaceKind::kEuclidean
                         : ocp::StateSpaceKind::kTangent;
  });
}

void readRti(const Reader& rd, const YAML::Node& n, nmpc::RtiSettings* s) {
  const std::string path = "rti";
  rd.checkMap(n, path,
              {"iterations_per_step", "run_to_convergence", "max_iterations", "step_tolerance",
               "qp_solver", "feedback_budget_s", "orthonormality_tolerance", "projection_tolerance",
               "rate_sanity_factor", "relaxed_tolerance", "clip_tolerance"});
  ifPresent(n, path, "iterations_per_step",
            [&](auto& v, auto& f) { s->iterations_per_step = rd.integer(v, f); });
  ifPresent(n, path, "run_to_convergence",
            [&](auto& v, auto& f) { s->run_to_convergence = rd.boolean(v, f); });
  ifPresent(n, path, "max_iterations",
            [&](auto& v, auto& f) { s->max_iterations = rd.integer(v, f); });
  ifPresent(n, path, "step_tolerance",
            [&](auto& v, auto& f) { s->step_tolerance = rd.number(v, f); });
  ifPresent(n, path, "qp_solver", [&](auto& v, auto& f) {
    s->qp_solver = rd.choice(v, f, {"condensing", "riccati"}) == 0 ? "condensing" : "riccati";
  });
  ifPresent(n, path, "feedback_budget_s",
            [&](auto& v, auto& f) { s->feedback_budget_s = rd.number(v, f); });
  ifPresent(n, path, "orthonormality_tolerance",
            [&](auto& v, auto& f) { s->orthonormality_tolerance = rd.number(v, f); });
  ifPresent(n, path, "projection_tolerance",
            [&](auto& v, auto& f) { s->projection_tolerance = rd.number(v, f); });
  ifPresent(n, path, "rate_sanity_factor",
            [&](auto& v, auto& f) { s->rate_sanity_factor = rd.number(v, f); });
  ifPresent(n, path, "relaxed_tolerance",
            [&](auto& v, auto& f) { s->relaxed_tolerance = rd.number(v, f); });
  ifPresent(n, path, "clip_tolerance",
            [&](auto& v, auto& f) { s->clip_tolerance = rd.number(v, f); });
}

void readGovernor(const Reader& rd, const YAML::Node& n, nmpc::GovernorSettings* s) {
  const std::string path = "governor";
  rd.checkMap(n, path,
              {"enabled", "engage_angle_deg", "release_angle_deg", "tilt_acceleration_fraction",
               "tilt_deceleration_fraction", "yaw_acceleration_fraction",
               "yaw_deceleration_fraction", "heading_after_tilt_deg", "rate_fraction",
               "sticky_band_deg", "turning_thrust_fraction", "cone_margin"});
  ifPresent(n, path, "enabled", [&](auto& v, auto& f) { s->enabled = rd.boolean(v, f); });
  ifPresent(n, path, "engage_angle_deg",
            [&](auto& v, auto& f) { s->engage_angle_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "release_angle_deg",
            [&](auto& v, auto& f) { s->release_angle_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "tilt_acceleration_fraction",
            [&](auto& v, auto& f) { s->tilt_acceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "tilt_deceleration_fraction",
            [&](auto& v, auto& f) { s->tilt_deceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "yaw_acceleration_fraction",
            [&](auto& v, auto& f) { s->yaw_acceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "yaw_deceleration_fraction",
            [&](auto& v, auto& f) { s->yaw_deceleration_fraction = rd.number(v, f); });
  ifPresent(n, path, "heading_after_tilt_deg",
            [&](auto& v, auto& f) { s->heading_after_tilt_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "rate_fraction",
            [&](auto& v, auto& f) { s->rate_fraction = rd.number(v, f); });
  ifPresent(n, path, "sticky_band_deg",
            [&](auto& v, auto& f) { s->sticky_band_rad = rd.number(v, f) * kDeg; });
  ifPresent(n, path, "turning_thrust_fraction",
            [&](auto& v, auto& f) { s->turning_thrust_fraction = rd.number(v, f); });
  ifPresent(n, path, "cone_margin", [&](auto& v, auto& f) { s->cone_margin = rd.number(v, f); });
}

/// The node at a dotted path (for the line of a validation error); undefined if absent.
YAML::Node find(YAML::Node n, const std::string& path) {
  std::stringstream ss(path);
  std::string key;
  while (std::getline(ss, key, '.')) {
    if (!n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    n = n[key];
    if (!n.IsDefined()) return n;
  }
  return n;
}

}  // namespace

nmpc::NmpcControllerSettings parseNmpcConfig(const std::string& yaml_text,
                                             const std::string& source_name) {
  const Reader rd(source_name);
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(source_name, "", "not valid YAML: " + e.msg,
                      e.mark.is_null() ? 0 : e.mark.line + 1);
  }
  nmpc::NmpcControllerSettings s;
  if (root.IsNull()) return s;  // an empty document: all defaults
  rd.checkMap(root, "", {"ocp", "rti", "governor", "control_period_s"});
  ifPresent(root, "", "ocp", [&](auto& v, auto&) { readOcp(rd, v, &s.ocp); });
  ifPresent(root, "", "rti", [&](auto& v, auto&) { readRti(rd, v, &s.rti); });
  ifPresent(root, "", "governor", [&](auto& v, auto&) { readGovernor(rd, v, &s.governor); });
  ifPresent(root, "", "control_period_s",
            [&](auto& v, auto& f) { s.control_period_s = rd.number(v, f); });
  const std::string err = nmpc::validate(s);
  if (!err.empty()) {
    // validate() starts its message with the field path ("ocp.weights.R_U must be ...").
    const std::string first = err.substr(0, err.find(' '));
    const std::string problem = err.substr(first.size() + 1);
    std::string yaml_field = first.back() == ':' ? first.substr(0, first.size() - 1) : first;
    for (const char* deg : {"omega_max_rad_s", "cone_angle_rad", "engage_angle_rad",
                            "release_angle_rad", "heading_after_tilt_rad", "sticky_band_rad"}) {
      // The file gives these in degrees; the message's value is in radians.
      const std::string key(deg);
      const std::size_t at = yaml_field.find(key);
      if (at != std::string::npos) {
        yaml_field.replace(at, key.size(),
                           key == "omega_max_rad_s" ? std::string("omega_max_deg_s")
                                                    : key.substr(0, key.size() - 4) + "_deg");
      }
    }
    rd.fail(find(root, yaml_field), yaml_field, problem + " (value in SI units)");
  }
  return s;
}

nmpc::NmpcControllerSettings loadNmpcConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open the file");
  std::stringstream buf;
  buf << in.rdbuf();
  return parseNmpcConfig(buf.str(), path);
}

}  // namespace so3nmpc
