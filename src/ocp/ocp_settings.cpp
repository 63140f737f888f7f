#include "so3nmpc/ocp/ocp_settings.hpp"

#include <cmath>
#include <sstream>

namespace so3nmpc::ocp {

namespace {

bool finiteNonNegative(const Vec3& v) { return v.allFinite() && (v.array() >= 0.0).all(); }

std::string vec(const Vec3& v) {
  std::ostringstream o;
  o << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return o.str();
}

std::string checkPenalty(const char* field, const SoftPenalty& p) {
  std::ostringstream e;
  if (!(std::isfinite(p.l1) && p.l1 > 0.0)) {
    e << field << ".l1 must be a positive number (a soft row needs an l1 weight), got " << p.l1;
  } else if (!(std::isfinite(p.l2) && p.l2 >= 0.0)) {
    e << field << ".l2 must be >= 0, got " << p.l2;
  }
  return e.str();
}

}  // namespace

std::string validate(const OcpSettings& s) {
  std::ostringstream e;
  if (s.num_intervals < 1 || s.num_intervals > kMaxIntervals) {
    e << "num_intervals must be in [1, " << kMaxIntervals << "], got " << s.num_intervals;
    return e.str();
  }
  if (!(std::isfinite(s.horizon_s) && s.horizon_s > 0.0)) {
    e << "horizon_s must be a positive number of seconds, got " << s.horizon_s;
    return e.str();
  }
  const OcpWeights& w = s.weights;
  if (!finiteNonNegative(w.Q_R)) return "weights.Q_R must be three numbers >= 0, got " + vec(w.Q_R);
  if (!finiteNonNegative(w.Q_omega)) {
    return "weights.Q_omega must be three numbers >= 0, got " + vec(w.Q_omega);
  }
  if (!(std::isfinite(w.Q_T) && w.Q_T >= 0.0)) {
    e << "weights.Q_T must be >= 0, got " << w.Q_T;
    return e.str();
  }
  if (!(std::isfinite(w.R_U) && w.R_U > 0.0)) {
    e << "weights.R_U must be > 0 (it makes every QP strictly convex in the thrusts), got "
      << w.R_U;
    return e.str();
  }
  if (!finiteNonNegative(w.Q_R_terminal)) {
    return "weights.Q_R_terminal must be three numbers >= 0, got " + vec(w.Q_R_terminal);
  }
  if (!finiteNonNegative(w.Q_omega_terminal)) {
    return "weights.Q_omega_terminal must be three numbers >= 0, got " + vec(w.Q_omega_terminal);
  }
  if (!finiteNonNegative(s.omega_max_rad_s)) {
    return "omega_max_rad_s must be three numbers >= 0 (0 = the vehicle's), got " +
           vec(s.omega_max_rad_s);
  }
  if (s.rate_constraints) {
    const std::string p = checkPenalty("rate_penalty", s.rate_penalty);
    if (!p.empty()) return p;
  }
  if (s.terminal_cone) {
    if (!(std::isfinite(s.cone_angle_rad) && s.cone_angle_rad > 0.0 && s.cone_angle_rad <= M_PI)) {
      e << "cone_angle_rad must be in (0, pi], got " << s.cone_angle_rad;
      return e.str();
    }
    const std::string p = checkPenalty("cone_penalty", s.cone_penalty);
    if (!p.empty()) return p;
  }
  if (s.state_space != StateSpaceKind::kEuclidean && s.state_space != StateSpaceKind::kTangent) {
    e << "state_space is not a known StateSpaceKind (value " << static_cast<int>(s.state_space)
      << ")";
    return e.str();
  }
  const std::string ierr = validate(s.integrator);
  if (!ierr.empty()) return "integrator: " + ierr;
  return {};
}

}  // namespace so3nmpc::ocp
