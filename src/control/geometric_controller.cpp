#include "so3nmpc/control/geometric_controller.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "so3nmpc/control/reference.hpp"
#include "so3nmpc/control/rotor_drag.hpp"
#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

namespace {

bool positive(const Vec3& v) { return v.allFinite() && (v.array() > 0.0).all(); }

bool finite(const StateEstimate& x) {
  return x.p_W.allFinite() && x.v_W.allFinite() && x.R_WB.allFinite() && x.omega_B.allFinite();
}

bool finite(const FlatReference& r) {
  return r.p_W.allFinite() && r.v_W.allFinite() && r.a_W.allFinite() && r.j_W.allFinite() &&
         std::isfinite(r.yaw_rad) && std::isfinite(r.yaw_rate_rad_s);
}

}  // namespace

std::string validate(const GeometricSettings& s) {
  std::ostringstream e;
  const std::pair<const char*, Vec3> gains[] = {
      {"position.k_position_1_s2", s.position.k_position_1_s2},
      {"position.k_velocity_1_s", s.position.k_velocity_1_s},
      {"attitude.k_attitude_1_s2", s.attitude.k_attitude_1_s2},
      {"attitude.k_rate_1_s", s.attitude.k_rate_1_s}};
  for (const auto& [name, v] : gains) {
    if (!positive(v)) {
      e << name << " must be three positive numbers, got [" << v.transpose() << "]";
      return e.str();
    }
  }
  if (!(s.position.max_tilt_rad > 0.0 && s.position.max_tilt_rad < 0.5 * M_PI)) {
    e << "position.max_tilt_rad must be in (0, pi/2), got " << s.position.max_tilt_rad;
    return e.str();
  }
  if (!(s.position.min_vertical_thrust_fraction >= 0.0 &&
        s.position.min_vertical_thrust_fraction < 1.0)) {
    e << "position.min_vertical_thrust_fraction must be in [0, 1), got "
      << s.position.min_vertical_thrust_fraction;
    return e.str();
  }
  if (!(s.position.max_thrust_fraction > 0.0 && s.position.max_thrust_fraction <= 1.0)) {
    e << "position.max_thrust_fraction must be in (0, 1], got " << s.position.max_thrust_fraction;
    return e.str();
  }
  return {};
}

LeePositionController::LeePositionController(const Vehicle& vehicle, const LeePositionGains& gains)
    : mass_(vehicle.mass()),
      max_thrust_N_(gains.max_thrust_fraction * vehicle.rotorCount() * vehicle.params().f_max_N),
      drag_per_mass_(gains.rotor_drag_feedforward ? linearRotorDragPerMass(vehicle) : 0.0),
      gains_(gains) {}

void LeePositionController::notifyRotorFailure(int /*rotor*/) { free_heading_ = true; }

AttitudeTarget LeePositionController::update(const StateEstimate& x, const FlatReference& ref) {
  AttitudeTarget t;
  t.free_heading = free_heading_;
  const double hover_N = mass_ * kGravity;
  if (!finite(x) || !finite(ref)) {
    // Nothing to track: ask for level hover thrust at the last sane heading.
    const double psi = x.R_WB.allFinite() ? so3::heading(x.R_WB) : 0.0;
    t.R_d = so3::desiredAttitude(Vec3::UnitZ(), std::isfinite(psi) ? psi : 0.0);
    t.thrust_N = hover_N;
    return t;
  }
  const Vec3 e_x = x.p_W - ref.p_W;
  const Vec3 e_v = x.v_W - ref.v_W;
  const Vec3 a_cmd =
      -gains_.k_position_1_s2.cwiseProduct(e_x) - gains_.k_velocity_1_s.cwiseProduct(e_v) + ref.a_W +
      rotorDragFeedForward(drag_per_mass_, ref.v_W, x.R_WB.col(2));
  Vec3 T = mass_ * (a_cmd + Vec3(0.0, 0.0, kGravity));
  // Limits, in order: enough vertical thrust, bounded tilt, bounded magnitude.
  T.z() = std::max(T.z(), gains_.min_vertical_thrust_fraction * hover_N);
  const double horizontal = T.head<2>().norm();
  const double max_horizontal = T.z() * std::tan(gains_.max_tilt_rad);
  if (horizontal > max_horizontal) T.head<2>() *= max_horizontal / horizontal;
  const double magnitude = T.norm();
  if (magnitude > max_thrust_N_) T *= max_thrust_N_ / magnitude;

  const double psi = free_heading_ ? so3::heading(x.R_WB) : ref.yaw_rad;
  const double psi_dot = free_heading_ ? 0.0 : ref.yaw_rate_rad_s;
  t.R_d = so3::desiredAttitude(T, psi);
  t.omega_d = desiredBodyRate(T, mass_ * ref.j_W, psi, psi_dot);
  t.thrust_N = T.norm();
  return t;
}

LeeAttitudeController::LeeAttitudeController(const Vehicle& vehicle, const LeeAttitudeGains& gains)
    : J_(vehicle.inertia()),
      K_R_(vehicle.inertia() * gains.k_attitude_1_s2.asDiagonal()),
      K_w_(vehicle.inertia() * gains.k_rate_1_s.asDiagonal()),
      hover_thrust_N_(vehicle.hoverThrustPerRotor()),
      gains_(gains),
      allocator_(vehicle, gains.allocation) {}

void LeeAttitudeController::notifyRotorFailure(int rotor) {
  allocator_.setRotorBounds(rotor, 0.0, 0.0);
}

RotorCommand LeeAttitudeController::update(const StateEstimate& x, const AttitudeTarget& target) {
  RotorCommand cmd;
  const bool target_ok = target.R_d.allFinite() && target.omega_d.allFinite() &&
                         std::isfinite(target.thrust_N);
  if (!finite(x) || !target_ok) {
    moment_B_.setZero();
    cmd.thrust_N = RotorVec::Constant(allocator_.lowerBounds().size(), hover_thrust_N_)
                       .cwiseMax(allocator_.lowerBounds())
                       .cwiseMin(allocator_.upperBounds());
    cmd.status = ControlStatus::kInvalidInput;
    return cmd;
  }
  const Mat3& R = x.R_WB;
  const Vec3& w = x.omega_B;
  Vec3 e_R = so3::attitudeError(R, target.R_d);
  Vec3 e_w = so3::rateError(R, w, target.R_d, target.omega_d);
  if (target.free_heading) {
    e_R.z() = 0.0;
    e_w.z() = 0.0;
  }
  const Vec3 w_d_B = R.transpose() * (target.R_d * target.omega_d);
  moment_B_ = -K_R_ * e_R - K_w_ * e_w + w.cross(J_ * w) - J_ * (so3::hat(w) * w_d_B);
  double thrust = target.thrust_N;
  if (gains_.project_thrust) thrust *= std::max(0.0, R.col(2).dot(target.R_d.col(2)));
  Vec4 wrench;
  wrench << thrust, moment_B_;
  cmd.thrust_N = allocator_.allocate(wrench);
  cmd.qp_iterations = allocator_.lastIterations();
  return cmd;
}

std::unique_ptr<CascadeController> makeGeometricController(const Vehicle& vehicle,
                                                           const GeometricSettings& settings) {
  const std::string err = validate(settings);
  if (!err.empty()) throw std::invalid_argument("geometric controller: " + err);
  return std::make_unique<CascadeController>(
      std::make_unique<LeePositionController>(vehicle, settings.position),
      std::make_unique<LeeAttitudeController>(vehicle, settings.attitude), "geometric");
}

}  // namespace so3nmpc
