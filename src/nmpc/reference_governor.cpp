#include "so3nmpc/nmpc/reference_governor.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc::nmpc {

namespace {

/// The angle about the horizontal body axis `axis` that turns b3 (e3) closest to z_d (b3_d in
/// body axes), in [0, 2 pi): rotating e3 about it by x gives e3 cos x + (axis x e3) sin x.
double angleToClosestApproach(const Vec3& z_d, const Vec3& axis) {
  const double x = std::atan2(z_d.dot(axis.cross(Vec3::UnitZ())), z_d.z());
  return x < 0.0 ? x + 2.0 * M_PI : x;
}

/// A share of an authority estimate; above 1 allowed because the estimate is a lower bound.
bool fraction(double v) { return std::isfinite(v) && v > 0.0 && v <= 2.0; }

/// Every rotor has a range (a failed one has none): the half-turn's pattern and the spin
/// target need them all.
bool allRotorsWork(int n, const RotorVec& f_min, const RotorVec& f_max) {
  return (f_max.head(n).array() > f_min.head(n).array()).all();
}

/// Empty if usable, else the bad field (prefixed half_turn.) and its value.
std::string halfTurnError(const HalfTurnSchedule& h) {
  std::ostringstream e;
  if (!(std::isfinite(h.tilt_band_rad) && h.tilt_band_rad >= 0.0 && h.tilt_band_rad < M_PI / 2)) {
    e << "half_turn.tilt_band_rad must be in [0, pi/2), got " << h.tilt_band_rad;
  } else if (!(std::isfinite(h.max_rate_rad_s) && h.max_rate_rad_s >= 0.0)) {
    e << "half_turn.max_rate_rad_s must be >= 0, got " << h.max_rate_rad_s;
  } else if (!(std::isfinite(h.axis_band_rad) && h.axis_band_rad >= 0.0 &&
               h.axis_band_rad <= M_PI / 4)) {
    e << "half_turn.axis_band_rad must be in [0, pi/4], got " << h.axis_band_rad;
  } else if (!fraction(h.acceleration_fraction)) {
    e << "half_turn.acceleration_fraction must be in (0, 2], got " << h.acceleration_fraction;
  } else if (!fraction(h.deceleration_fraction)) {
    e << "half_turn.deceleration_fraction must be in (0, 2], got " << h.deceleration_fraction;
  } else if (!fraction(h.boost_fraction)) {
    e << "half_turn.boost_fraction must be in (0, 2], got " << h.boost_fraction;
  } else if (!(std::isfinite(h.boost_band_rad) && h.boost_band_rad >= 0.0 &&
               h.boost_band_rad <= M_PI)) {
    e << "half_turn.boost_band_rad must be in [0, pi], got " << h.boost_band_rad;
  } else if (!(std::isfinite(h.braking_lead_s) && h.braking_lead_s >= 0.0)) {
    e << "half_turn.braking_lead_s must be >= 0, got " << h.braking_lead_s;
  } else if (!(std::isfinite(h.collective_lead_s) && h.collective_lead_s >= 0.0)) {
    e << "half_turn.collective_lead_s must be >= 0, got " << h.collective_lead_s;
  } else if (!(std::isfinite(h.input_weight_factor) && h.input_weight_factor > 0.0)) {
    e << "half_turn.input_weight_factor must be positive, got " << h.input_weight_factor;
  }
  return e.str();
}

/// The same for the spin target (prefixed spin.).
std::string spinError(const SpinTarget& p) {
  std::ostringstream e;
  if (!(std::isfinite(p.min_rate_rad_s) && p.min_rate_rad_s > 0.0)) {
    e << "spin.min_rate_rad_s must be positive, got " << p.min_rate_rad_s;
  } else if (!(std::isfinite(p.exit_angle_rad) && p.exit_angle_rad >= 0.0 &&
               p.exit_angle_rad < M_PI)) {
    e << "spin.exit_angle_rad must be in [0, pi), got " << p.exit_angle_rad;
  } else if (!(std::isfinite(p.step_rad) && p.step_rad > 0.0 && p.step_rad < 0.5 * M_PI)) {
    e << "spin.step_rad must be in (0, pi/2) (the error must stay below 90 deg), got "
      << p.step_rad;
  }
  return e.str();
}

/// The same for the sink collective (prefixed sink.).
std::string sinkError(const SinkCollective& p) {
  std::ostringstream e;
  const auto underHalfPi = [](double x) { return std::isfinite(x) && x >= 0.0 && x < 0.5 * M_PI; };
  if (!underHalfPi(p.max_tilt_rad)) {
    e << "sink.max_tilt_rad must be in [0, pi/2), got " << p.max_tilt_rad;
  } else if (!(std::isfinite(p.min_spin_rad_s) && p.min_spin_rad_s >= 0.0)) {
    e << "sink.min_spin_rad_s must be >= 0, got " << p.min_spin_rad_s;
  } else if (!(std::isfinite(p.max_cross_rate_rad_s) && p.max_cross_rate_rad_s >= 0.0)) {
    e << "sink.max_cross_rate_rad_s must be >= 0, got " << p.max_cross_rate_rad_s;
  } else if (!underHalfPi(p.spin_target_max_tilt_rad)) {
    e << "sink.spin_target_max_tilt_rad must be in [0, pi/2), got " << p.spin_target_max_tilt_rad;
  } else if (!underHalfPi(p.max_cone_rad)) {
    e << "sink.max_cone_rad must be in [0, pi/2), got " << p.max_cone_rad;
  } else if (!underHalfPi(p.spin_target_max_cone_rad)) {
    e << "sink.spin_target_max_cone_rad must be in [0, pi/2), got " << p.spin_target_max_cone_rad;
  } else if (!(p.cone_max_spin_rad_s >= 0.0)) {
    e << "sink.cone_max_spin_rad_s must be >= 0 (.inf: no bound), got " << p.cone_max_spin_rad_s;
  }
  return e.str();
}

}  // namespace

std::string validate(const GovernorSettings& s) {
  std::ostringstream e;
  if (!(std::isfinite(s.engage_angle_rad) && s.engage_angle_rad > 0.0 &&
        s.engage_angle_rad < M_PI)) {
    e << "engage_angle_rad must be in (0, pi), got " << s.engage_angle_rad;
  } else if (!(std::isfinite(s.release_angle_rad) && s.release_angle_rad > 0.0 &&
               s.release_angle_rad <= s.engage_angle_rad)) {
    e << "release_angle_rad must be in (0, engage_angle_rad = " << s.engage_angle_rad << "], got "
      << s.release_angle_rad;
  } else if (!fraction(s.tilt_acceleration_fraction)) {
    e << "tilt_acceleration_fraction must be in (0, 2], got " << s.tilt_acceleration_fraction;
  } else if (!fraction(s.tilt_deceleration_fraction)) {
    e << "tilt_deceleration_fraction must be in (0, 2], got " << s.tilt_deceleration_fraction;
  } else if (!fraction(s.yaw_acceleration_fraction)) {
    e << "yaw_acceleration_fraction must be in (0, 2], got " << s.yaw_acceleration_fraction;
  } else if (!fraction(s.yaw_deceleration_fraction)) {
    e << "yaw_deceleration_fraction must be in (0, 2], got " << s.yaw_deceleration_fraction;
  } else if (!(std::isfinite(s.rate_fraction) && s.rate_fraction > 0.0 && s.rate_fraction <= 1.0)) {
    e << "rate_fraction must be in (0, 1], got " << s.rate_fraction;
  } else if (!(std::isfinite(s.sticky_band_rad) && s.sticky_band_rad >= 0.0 &&
               s.sticky_band_rad < M_PI / 2)) {
    e << "sticky_band_rad must be in [0, pi/2), got " << s.sticky_band_rad;
  } else if (!(std::isfinite(s.heading_after_tilt_rad) && s.heading_after_tilt_rad >= 0.0)) {
    e << "heading_after_tilt_rad must be >= 0, got " << s.heading_after_tilt_rad;
  } else if (!(std::isfinite(s.turning_thrust_fraction) && s.turning_thrust_fraction >= 0.0)) {
    e << "turning_thrust_fraction must be >= 0, got " << s.turning_thrust_fraction;
  } else if (!(std::isfinite(s.braking_lead_s) && s.braking_lead_s >= 0.0)) {
    e << "braking_lead_s must be >= 0, got " << s.braking_lead_s;
  } else if (!(std::isfinite(s.coast_start_angle_rad) && s.coast_start_angle_rad >= 0.0 &&
               s.coast_start_angle_rad < M_PI / 2)) {
    e << "coast_start_angle_rad must be in [0, pi/2), got " << s.coast_start_angle_rad;
  } else if (!(std::isfinite(s.coast_end_angle_rad) &&
               s.coast_end_angle_rad >= s.coast_start_angle_rad && s.coast_end_angle_rad < M_PI / 2)) {
    e << "coast_end_angle_rad must be in [coast_start_angle_rad = " << s.coast_start_angle_rad
      << ", pi/2), got " << s.coast_end_angle_rad;
  } else if (!(std::isfinite(s.input_weight_factor) && s.input_weight_factor > 0.0)) {
    e << "input_weight_factor must be positive, got " << s.input_weight_factor;
  } else if (!(std::isfinite(s.coast_rate_rad_s) && s.coast_rate_rad_s > 0.0)) {
    e << "coast_rate_rad_s must be positive, got " << s.coast_rate_rad_s;
  } else if (!(std::isfinite(s.coast_repeat_rate_rad_s) && s.coast_repeat_rate_rad_s >= 0.0)) {
    e << "coast_repeat_rate_rad_s must be >= 0, got " << s.coast_repeat_rate_rad_s;
  } else if (!(std::isfinite(s.coast_thrust_fraction) && s.coast_thrust_fraction > 0.0 &&
               s.coast_thrust_fraction <= 1.0)) {
    e << "coast_thrust_fraction must be in (0, 1], got " << s.coast_thrust_fraction;
  } else if (!(std::isfinite(s.release_rate_rad_s) && s.release_rate_rad_s > 0.0)) {
    e << "release_rate_rad_s must be positive, got " << s.release_rate_rad_s;
  } else if (!(std::isfinite(s.inverted_thrust_fraction) && s.inverted_thrust_fraction >= 0.0)) {
    e << "inverted_thrust_fraction must be >= 0, got " << s.inverted_thrust_fraction;
  } else if (!fraction(s.saving_acceleration_fraction)) {
    e << "saving_acceleration_fraction must be in (0, 2], got " << s.saving_acceleration_fraction;
  } else if (!fraction(s.saving_deceleration_fraction)) {
    e << "saving_deceleration_fraction must be in (0, 2], got " << s.saving_deceleration_fraction;
  } else if (!fraction(s.saving_reversal_fraction)) {
    e << "saving_reversal_fraction must be in (0, 2], got " << s.saving_reversal_fraction;
  } else if (!fraction(s.saving_boost_fraction)) {
    e << "saving_boost_fraction must be in (0, 2], got " << s.saving_boost_fraction;
  } else if (!(std::isfinite(s.saving_boost_band_rad) && s.saving_boost_band_rad >= 0.0 &&
               s.saving_boost_band_rad <= M_PI)) {
    e << "saving_boost_band_rad must be in [0, pi], got " << s.saving_boost_band_rad;
  } else if (!(std::isfinite(s.cone_margin) && s.cone_margin >= 0.0)) {
    e << "cone_margin must be >= 0, got " << s.cone_margin;
  } else if (!(std::isfinite(s.overshoot_cross_braking_fraction) &&
               s.overshoot_cross_braking_fraction >= 0.0 &&
               s.overshoot_cross_braking_fraction <= 2.0)) {
    e << "overshoot_cross_braking_fraction must be in [0, 2], got "
      << s.overshoot_cross_braking_fraction;
  }
  if (e.tellp() != 0) return e.str();
  // The sub-settings in the order their fields appear: the first bad one is reported.
  for (const std::string& sub : {halfTurnError(s.half_turn), spinError(s.spin), sinkError(s.sink)})
    if (!sub.empty()) return sub;
  return {};
}

double availableAngularAcceleration(const Vehicle& v, const RotorVec& f_min, const RotorVec& f_max,
                                    double thrust_N, const Vec3& a) {
  // Least-norm allocation over the rotors that have a range (a failed rotor has none).
  const int n = v.rotorCount();
  AllocationMatrix A = v.allocation();
  for (int i = 0; i < n; ++i) {
    if (!(f_max(i) > f_min(i))) A.col(i).setZero();
  }
  const Eigen::FullPivLU<Eigen::Matrix4d> lu(Eigen::Matrix4d(A * A.transpose()));
  if (!lu.isInvertible()) return 0.0;
  const Eigen::Matrix<double, Eigen::Dynamic, 4, 0, kMaxRotors, 4> pinv =
      A.transpose() * lu.inverse();
  const RotorVec base = pinv.col(0) * thrust_N;
  const RotorVec dir = pinv.rightCols<3>() * (v.inertia() * a);  // thrusts per rad/s^2
  double lambda = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    if (base(i) < f_min(i) - 1e-9 || base(i) > f_max(i) + 1e-9) return 0.0;
    if (dir(i) > 1e-12) lambda = std::min(lambda, (f_max(i) - base(i)) / dir(i));
    if (dir(i) < -1e-12) lambda = std::min(lambda, (f_min(i) - base(i)) / dir(i));
  }
  return std::isfinite(lambda) ? std::max(0.0, lambda) : 0.0;
}

double maxTiltAcceleration(const Vehicle& v, const RotorVec& f_min, const RotorVec& f_max,
                           const Vec3& a) {
  const AllocationMatrix& A = v.allocation();  // rows: thrust, Mx, My, Mz per unit thrust
  double lo = 0.0, hi = 0.0;
  for (int i = 0; i < v.rotorCount(); ++i) {
    const double p = a.x() * A(1, i) + a.y() * A(2, i);
    hi += p * (p > 0.0 ? f_max(i) : f_min(i));
    lo += p * (p > 0.0 ? f_min(i) : f_max(i));
  }
  // a^T M ranges over [lo, hi]; a turn speeds up with one end and brakes with the other, so
  // the smaller magnitude bounds both (hexacopter roll: 2 l f_max each way).
  const double moment = std::max(0.0, std::min(hi, -lo));
  const double inertia = a.dot(v.inertia() * a);
  return inertia > 0.0 ? moment / inertia : 0.0;
}

ReferenceGovernor::ReferenceGovernor(const Vehicle& vehicle, const GovernorSettings& s,
                                     const Vec3& omega_max_rad_s, double dt_s, int N)
    : vehicle_(&vehicle),
      settings_(s),
      omega_max_(omega_max_rad_s),
      tilt_rate_cap_(s.rate_fraction * std::min(omega_max_rad_s.x(), omega_max_rad_s.y())),
      dt_(dt_s),
      N_(N) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("GovernorSettings: " + err);
  if (N < 1 || N + 1 > GovernedReference::kMaxNodes) {
    throw std::invalid_argument("ReferenceGovernor: N must be in [1, " +
                                std::to_string(GovernedReference::kMaxNodes - 1) + "], got " +
                                std::to_string(N));
  }
  if (!(std::isfinite(dt_s) && dt_s > 0.0)) {
    throw std::invalid_argument("ReferenceGovernor: dt_s must be positive, got " +
                                std::to_string(dt_s));
  }
  if (!(omega_max_rad_s.allFinite() && (omega_max_rad_s.array() > 0.0).all())) {
    throw std::invalid_argument("ReferenceGovernor: omega_max_rad_s must be positive");
  }
  const Mat3& J = vehicle.inertia();
  roll_axis_ = J(0, 0) <= J(1, 1) ? 0 : 1;
}

void ReferenceGovernor::reset() {
  engaged_ = false;
  have_sticky_ = false;
  long_way_ = false;
  long_way_spun_ = false;
  round_bottom_left_ = false;
  overshoot_ = false;
  coasting_ = false;
  coast_used_ = false;
  half_turn_ = false;
  spinning_ = false;
}

void ReferenceGovernor::profile(double goal, double v0, const ProfileLimits& lim,
                                std::array<double, GovernedReference::kMaxNodes>* s,
                                std::array<double, GovernedReference::kMaxNodes>* v) const {
  const double accel = lim.accel, decel = lim.decel, reverse = lim.reverse, boost = lim.boost,
               boost_for = lim.boost_for, v_cap = lim.v_cap;
  double pos = 0.0, vel = v0;
  for (int k = 0; k <= N_; ++k) {
    (*s)[static_cast<std::size_t>(k)] = pos;
    (*v)[static_cast<std::size_t>(k)] = vel;
    // Fastest rate from which the vehicle can still stop at the goal, capped.
    // Braking starts braking_lead_s late (motor lag, the control step): the distance covered
    // meanwhile is not there to stop in.
    const double rem = goal - pos;
    const double lead = lim.lead * std::abs(vel);
    const double v_stop =
        std::copysign(std::sqrt(2.0 * decel * std::max(0.0, std::abs(rem) - lead)), rem);
    const double v_des = std::clamp(v_stop, -v_cap, v_cap);
    // Speeding up (away from zero rate) uses accel, slowing down decel.
    const bool speeding_up = std::abs(v_des) > std::abs(vel) && v_des * vel >= 0.0;
    const bool away = vel * rem < 0.0;
    const double dv_max =
        (away          ? std::max({accel, decel, reverse})
         : speeding_up ? (std::abs(pos) < boost_for ? std::max(accel, boost) : accel)
                       : std::max(accel, decel)) *
        dt_;
    const double next = vel + std::clamp(v_des - vel, -dv_max, dv_max);
    pos += 0.5 * (vel + next) * dt_;
    vel = next;
  }
}

bool ReferenceGovernor::plan(const Mat3& R, const Vec3& omega_B, const AttitudeTarget& target,
                             const RotorVec& f_min, const RotorVec& f_max, GovernedReference* out) {
  if (!settings_.enabled) return false;
  const Mat3 E = R.transpose() * target.R_d;  // the error in the body frame of R
  // With a free heading only the tilt is an error.
  const double theta =
      target.free_heading ? std::atan2(E.col(2).head<2>().norm(), E(2, 2)) : so3::angle(E);
  // Hand R_d back only once the turn has also been braked: released at speed, the NMPC's 50 ms
  // horizon sees the overshoot too late to stop it.
  const Vec3 rate_error = omega_B - E * target.omega_d;
  if (engaged_ && theta < settings_.release_angle_rad &&
      rate_error.norm() < settings_.release_rate_rad_s) {
    reset();
    return false;
  }
  const bool engaging = !engaged_;
  if (engaging) {
    if (!(theta > settings_.engage_angle_rad)) return false;
    engaged_ = true;
  }
  const bool free_heading = target.free_heading;
  const Vec3 e3 = Vec3::UnitZ();
  const Vec3 roll = Vec3::Unit(roll_axis_);

  // Tilt part: the rotation about a horizontal body axis that takes b3 onto b3_d.
  const Vec3 z_d = E.col(2);
  const Vec3 h(-z_d.y(), z_d.x(), 0.0);  // e3 x z_d
  const double hn = h.norm();
  double theta_t = std::atan2(hn, z_d.z());
  Vec3 a = hn > 1e-9 ? Vec3(h / hn) : roll;
  if (long_way_) {
    // The way round is given up when it no longer holds: spun up about b3 on the way (the
    // gyroscopic coupling: the spin target takes over, the short way), a rotor lost, or the
    // turn about the sticky axis stopped or reversed (coming back after all: going on would
    // plan a loop from near b3_d).
    Vec3 as;
    const bool still_round = stickyAxisInBody(R, &as) && omega_B.dot(as) > 0.0;
    const bool spun_up = !(std::abs(omega_B.z()) < settings_.spin.min_rate_rad_s);
    if (!still_round || spun_up || !allRotorsWork(vehicle_->rotorCount(), f_min, f_max)) {
      long_way_ = false;
      have_sticky_ = false;
      if (spun_up) long_way_spun_ = true;
    }
  }
  Vec3 round_axis;
  if (!long_way_ && !(theta_t > M_PI - settings_.sticky_band_rad) &&
      longWayIsBetter(omega_B, a, z_d, theta_t, f_min, f_max, &round_axis)) {
    // The sticky axis below takes it from here, about the rate's own axis (-a turning straight
    // away: the angle to b3_d is then 2 pi - theta_t).
    // Not a half-turn from rest any more: that schedule's collective lead would read the rate
    // toward upside down as turning up.
    long_way_ = true;
    half_turn_ = false;
    sticky_axis_W_ = R * round_axis;
    have_sticky_ = true;
  }
  if (theta_t > M_PI - settings_.sticky_band_rad || long_way_) {
    bool chosen = false;
    if (have_sticky_) chosen = stickyAxisInBody(R, &a);
    if (!chosen) {
      // (Nearly) upside down: the shortest tilt direction is set by noise, so choose on purpose.
      // Exactly upside down E is a half-turn about a horizontal axis: follow it if the heading
      // matters (no heading is lost), else roll about the axis that turns fastest.
      a = roll;
      if (!free_heading) {
        Vec3 l = so3::log(E);
        l.z() = 0.0;
        if (l.norm() > 1e-6) a = l.normalized();
      }
      if (omega_B.dot(a) < 0.0) a = -a;  // go with the motion there is
    }
    // Keep the direction: the angle about a to b3_d's closest approach, up to 2 pi.
    const double phi = angleToClosestApproach(z_d, a);
    theta_t = phi;
    // Past upside down the long way is the short way again.
    if (long_way_ && phi < M_PI - settings_.sticky_band_rad) long_way_ = false;
    sticky_axis_W_ = R * a;
    have_sticky_ = true;
  } else {
    have_sticky_ = false;
  }
  if (engaging) {
    // Decided once, now that the axis is known.
    const HalfTurnSchedule& ht = settings_.half_turn;
    const double cos_axis = std::cos(ht.axis_band_rad);
    half_turn_ = ht.enabled && settings_.altitude_saving_collective && !long_way_ &&
                 allRotorsWork(vehicle_->rotorCount(), f_min, f_max) &&
                 theta_t > M_PI - ht.tilt_band_rad && theta_t < M_PI + ht.tilt_band_rad &&
                 omega_B.norm() <= ht.max_rate_rad_s &&
                 std::max(std::abs(a.x()), std::abs(a.y())) >= cos_axis;
  }
  // Coasting through level (see the settings): hold the rate, every rotor at f_max.
  const double full = f_max.sum();
  const double T_req = std::max(0.0, target.thrust_N);
  const bool wants_all = T_req >= settings_.coast_thrust_fraction * full;
  bool coast = false;
  if (settings_.altitude_saving_collective && settings_.coast_start_angle_rad > 0.0) {
    if (coasting_) {
      coast = wants_all && theta_t < settings_.coast_end_angle_rad;
    } else if (!coast_used_ && wants_all && theta_t < settings_.coast_start_angle_rad &&
               omega_B.norm() <= settings_.coast_rate_rad_s) {
      coast = true;
      coast_used_ = true;
    } else if (wants_all && theta_t < settings_.coast_start_angle_rad &&
               omega_B.head<2>().norm() <= settings_.coast_repeat_rate_rad_s) {
      // Nearly level and falling, still engaged (a yaw spin to brake): hold the rates at full
      // collective instead of levelling the last degrees with moments the collective pays for.
      coast = true;
    }
  }
  coasting_ = coast;
  // Sinking near level in a spin (SinkCollective): full collective on every node. Every rotor
  // working only: with one failed, U_ss = f_max would drive the rotor opposite it, which the
  // failure mode keeps off.
  const SinkCollective& sk = settings_.sink;
  const bool spin_sink = wants_all && !(std::abs(omega_B.z()) < sk.min_spin_rad_s) &&
                         allRotorsWork(vehicle_->rotorCount(), f_min, f_max);
  const bool sink_gates = spin_sink && omega_B.head<2>().norm() <= sk.max_cross_rate_rad_s;
  // Or with the top of b3's nutation cone under a cone bound (see SinkCollective): the spin
  // carries b3 round the angular momentum, so the tilt now says little about the next 0.1 s.
  const double cone_top = spin_sink && !(std::abs(omega_B.z()) > sk.cone_max_spin_rad_s)
                              ? nutationConeTop(R, omega_B)
                              : std::numeric_limits<double>::infinity();
  const bool full_collective =
      (sink_gates && sk.max_tilt_rad > 0.0 && R(2, 2) > std::cos(sk.max_tilt_rad)) ||
      (sk.max_cone_rad > 0.0 && cone_top < sk.max_cone_rad);
  const bool full_under_spin = (sink_gates && sk.spin_target_max_tilt_rad > 0.0 &&
                                R(2, 2) > std::cos(sk.spin_target_max_tilt_rad)) ||
                               (sk.spin_target_max_cone_rad > 0.0 &&
                                cone_top < sk.spin_target_max_cone_rad);
  // The half-turn schedule ends with the half-turn: after the coast, or near b3_d if there was
  // none. What follows (braking an overshoot, noise) is ordinary governing; the schedule's heavy
  // input weight would leave it under-damped.
  if (half_turn_ && !coast && (coast_used_ || theta_t < settings_.release_angle_rad))
    half_turn_ = false;
  if (coast) {
    overshoot_ = false;  // the coast holds the rate: no approach to latch
    out->nodes = N_ + 1;
    out->spin_target = spinning_ = false;
    out->full_collective = full_collective;
    out->theta_tilt = theta_t;
    out->psi = 0.0;
    for (int k = 0; k <= N_; ++k) {
      const std::size_t kk = static_cast<std::size_t>(k);
      out->R_ref[kk] = R * so3::exp((k * dt_) * omega_B);
      out->omega_ref[kk] = omega_B;
      out->alpha_ref[kk].setZero();
      out->thrust[kk] = full;
      out->tilt_left[kk] = theta_t;
    }
    return true;
  }
  const Mat3 E_t = so3::exp(theta_t * a);
  const Mat3 E_r = E_t.transpose() * E;  // what is left: (mostly) a turn about b3
  const bool heading_now = !free_heading && theta_t < settings_.heading_after_tilt_rad;
  const double psi = heading_now ? std::atan2(E_r(1, 0), E_r(0, 0)) : 0.0;
  const double sigma = psi >= 0.0 ? 1.0 : -1.0;

  // Collective for the authority estimate: what node 0 will ask for.
  const double mid = 0.5 * (f_min.sum() + f_max.sum());
  const double T_d = std::max(0.0, target.thrust_N);
  const bool saving = settings_.altitude_saving_collective;
  const double toward = saving ? T_d : std::min(T_d, settings_.turning_thrust_fraction * mid);
  const double away = saving ? 0.0 : std::min(T_d, settings_.inverted_thrust_fraction * mid);
  const Vec3 b3d_W = target.R_d.col(2);
  const double cos_release = std::cos(settings_.release_angle_rad);
  // Full collective where the thrust is nearly back on b3_d (measured: waiting for the turn to
  // be braked as well loses more altitude than the braking authority it buys).
  const double collective_lead = half_turn_ ? settings_.half_turn.collective_lead_s : 0.0;
  const auto governedThrust = [&](const Mat3& R_ref, double rate) {
    const double c = R_ref.col(2).dot(b3d_W);
    if (c >= cos_release) return T_d * c;
    // Ask before the thrust turns upward by what the rotors need to spin up (only while the
    // node turns toward b3_d: a positive planned rate).
    const double lead_angle = std::min(std::max(0.0, rate) * collective_lead, 0.5 * M_PI);
    return c >= -std::sin(lead_angle) ? toward : away;
  };
  const double thrust = governedThrust(R, omega_B.dot(a));
  // Speeding up happens at the collective of where the vehicle is, braking (the second half of
  // a turn) at the collective of thrust pointing toward b3_d.
  const double avail_t = availableAngularAcceleration(*vehicle_, f_min, f_max, thrust, a);
  const double avail_brake =
      availableAngularAcceleration(*vehicle_, f_min, f_max, std::min(thrust, toward), a);
  // The saving schedule asks for no collective upside down, where the least-norm estimate then
  // finds no yaw authority at all and the heading profile would hold the spin instead of braking
  // it: estimate yaw at mid-range there (the allocation gives up yaw first anyway).
  const double yaw_thrust = saving && thrust < mid ? mid : thrust;
  const double avail_y =
      availableAngularAcceleration(*vehicle_, f_min, f_max, yaw_thrust, sigma * e3);
  const double cap_t = tilt_rate_cap_;
  const double cap_y = settings_.rate_fraction * omega_max_.z();
  // The largest tilt moment's acceleration: the saving profile's scale and the overshoot test.
  const double top = maxTiltAcceleration(*vehicle_, f_min, f_max, a);
  if (saving) {
    // Stopping a reversal with everything is for a tilt still to be done; on the last few
    // degrees (the heading phase) it makes roll and pitch chatter, which the slow yaw feels.
    const double reverse =
        theta_t > settings_.heading_after_tilt_rad ? settings_.saving_reversal_fraction * top : 0.0;
    // The half-turn schedule's shares, or the general ones.
    struct Shares {
      double accel, decel, boost, band, lead;
    };
    const HalfTurnSchedule& ht = settings_.half_turn;
    const GovernorSettings& g = settings_;
    const Shares sh =
        half_turn_ ? Shares{ht.acceleration_fraction, ht.deceleration_fraction, ht.boost_fraction,
                            ht.boost_band_rad, ht.braking_lead_s}
                   : Shares{g.saving_acceleration_fraction, g.saving_deceleration_fraction,
                            g.saving_boost_fraction, g.saving_boost_band_rad, g.braking_lead_s};
    ProfileLimits lim;
    lim.accel = sh.accel * top;
    lim.decel = sh.decel * top;
    lim.reverse = reverse;
    lim.boost = sh.boost * top;
    lim.boost_for = theta_t > M_PI - sh.band ? sh.band : 0.0;
    lim.v_cap = cap_t;
    lim.lead = sh.lead;
    profile(theta_t, omega_B.dot(a), lim, &s_t_, &v_t_);
  } else {
    ProfileLimits lim;
    lim.accel = settings_.tilt_acceleration_fraction * avail_t;
    lim.decel = settings_.tilt_deceleration_fraction * avail_brake;
    lim.v_cap = cap_t;
    lim.lead = settings_.braking_lead_s;
    profile(theta_t, omega_B.dot(a), lim, &s_t_, &v_t_);
  }
  ProfileLimits lim_y;
  lim_y.accel = settings_.yaw_acceleration_fraction * avail_y;
  lim_y.decel = settings_.yaw_deceleration_fraction * avail_y;
  lim_y.v_cap = cap_y;
  lim_y.lead = settings_.braking_lead_s;
  profile(std::abs(psi), sigma * omega_B.z(), lim_y, &s_y_, &v_y_);

  out->nodes = N_ + 1;
  out->theta_tilt = theta_t;
  out->psi = psi;
  // Too fast toward b3_d to stop there: keep the rate across the tilt axis (see
  // GovernorSettings::overshoot_cross_braking_fraction), braked linearly, and turn the path by it.
  const double v_toward = omega_B.dot(a);
  Vec3 cross = omega_B - v_toward * a;
  cross.z() = 0.0;
  const double cross_rate = cross.norm();
  // Latched for the approach (until the turn toward b3_d is over), so a rate near the threshold
  // does not keep and drop the cross rate on alternate steps; it starts only beyond the release
  // angle, where the tilt axis a is well defined.
  const bool approaching = settings_.overshoot_cross_braking_fraction > 0.0 && v_toward > 0.0 &&
                           cross_rate > 1e-9;
  overshoot_ = approaching &&
               (overshoot_ || (theta_t > settings_.release_angle_rad &&
                               v_toward * v_toward > 2.0 * kOvershootBrakingShare * top * theta_t));
  const double cross_braking = settings_.overshoot_cross_braking_fraction * top;
  const Vec3 cross_dir = cross_rate > 1e-9 ? Vec3(cross / cross_rate) : Vec3::Zero();
  for (int k = 0; k <= N_; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const Mat3 B = so3::exp(sigma * s_y_[kk] * e3);
    // The cross rate falls linearly to zero (at t_stop) and stays there; its angle is the
    // exact integral, so the attitude and the rate below describe the same path.
    const double t = k * dt_;
    double c_rate = 0.0, c_angle = 0.0;
    if (overshoot_) {
      const double t_stop = cross_braking > 0.0 ? cross_rate / cross_braking : t;
      const double ts = std::min(t, t_stop);
      c_rate = std::max(0.0, cross_rate - cross_braking * t);
      c_angle = cross_rate * ts - 0.5 * cross_braking * ts * ts;
    }
    const Vec3 phi = s_t_[kk] * a + c_angle * cross_dir;
    const Vec3 phi_dot = v_t_[kk] * a + c_rate * cross_dir;
    out->R_ref[kk] = R * so3::exp(phi) * B;
    // The body rate of R exp(phi(t)) is Jr(phi) phi_dot; with phi_dot parallel to phi (no cross
    // rate) that is phi_dot itself.
    const Vec3 body_rate = overshoot_ ? Vec3(so3::rightJacobian(phi) * phi_dot) : phi_dot;
    out->omega_ref[kk] = B.transpose() * body_rate + sigma * v_y_[kk] * e3;
    out->thrust[kk] = governedThrust(out->R_ref[kk], v_t_[kk]);
    out->tilt_left[kk] = std::abs(theta_t - s_t_[kk]);
  }
  for (int k = 0; k < N_; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    out->alpha_ref[kk] = (out->omega_ref[kk + 1] - out->omega_ref[kk]) / dt_;
  }
  out->alpha_ref[static_cast<std::size_t>(N_)].setZero();
  out->spin_target = spinTarget(R, omega_B, theta_t, a, f_min, f_max, out);
  out->full_collective = out->spin_target ? full_under_spin : full_collective;
  return true;
}

double ReferenceGovernor::nutationConeTop(const Mat3& R, const Vec3& omega_B) const {
  if (!omega_B.allFinite()) return std::numeric_limits<double>::infinity();
  const Vec3 h_B = vehicle_->inertia() * omega_B;
  const double h = h_B.norm();
  if (!(h > 1e-12)) return std::acos(std::clamp(R(2, 2), -1.0, 1.0));
  // Free of torque, b3 circles the angular momentum at the angle between them; the spin's sign
  // picks the end of h that b3 is near.
  const double sign = h_B.z() >= 0.0 ? 1.0 : -1.0;
  const double h_up = sign * (R * h_B).z() / h;
  const double half_angle = std::atan2(h_B.head<2>().norm(), std::abs(h_B.z()));
  return std::acos(std::clamp(h_up, -1.0, 1.0)) + half_angle;
}

bool ReferenceGovernor::stickyAxisInBody(const Mat3& R, Vec3* a) const {
  Vec3 as = R.transpose() * sticky_axis_W_;
  as.z() = 0.0;
  if (!(as.norm() > 0.1)) return false;
  *a = as.normalized();
  return true;
}

bool ReferenceGovernor::longWayIsBetter(const Vec3& omega_B, const Vec3& a, const Vec3& z_d,
                                        double theta_t, const RotorVec& f_min,
                                        const RotorVec& f_max, Vec3* round_axis) {
  const double v0 = -omega_B.dot(a);  // the rate away from b3_d
  if (!settings_.long_way || !(v0 > 0.0) || !allRotorsWork(vehicle_->rotorCount(), f_min, f_max))
    return false;
  // Armed below the yaw rate at which it is given up (plan), and never while the spin target
  // applies; once given up for the spin, only below kSpinLeaveRate x min_rate_rad_s (until
  // reset), so a yaw rate near the threshold does not arm and drop it on alternate steps where
  // the spin target does not take over (off, or at a tilt under its exit angle).
  const double arm_rate =
      (long_way_spun_ ? kSpinLeaveRate : 1.0) * settings_.spin.min_rate_rad_s;
  if (spinning_ || !(std::abs(omega_B.z()) < arm_rate)) return false;
  // The way round is the circle b3 is on: about the roll/pitch rate's own axis n, keeping all of
  // it (straight away from b3_d that is -a, through upside down). Its closest approach to b3_d,
  // the goal, lies more than pi ahead, since the turn is away from b3_d.
  const double rate = omega_B.head<2>().norm();
  const Vec3 n(omega_B.x() / rate, omega_B.y() / rate, 0.0);
  const double goal = angleToClosestApproach(z_d, n);
  if (!(goal > M_PI)) return false;  // b3_d (nearly) on b3: no tilt axis to turn away from
  // Mostly across the tilt axis and near the circle's lowest point (pi before the goal), the
  // ordinary plan (which asks for the cross rate to stop as well) was measured quicker: the turn
  // comes back up by itself, and the circle's miss of b3_d, often 30-45 deg there, is not flown.
  const Eigen::Vector2d cross = omega_B.head<2>() + v0 * a.head<2>();
  // Slow turns are not left to it: stopped and brought back, they sit near upside down. A fast
  // one left to it stays left while the plan brakes it through the slow rates (case 974 of the
  // 1003-case sweep, 121 deg, 12 rad/s: taken round once braked to 4.3 rad/s, 6.32 m lost from
  // 30 m instead of 4.98 m).
  if (cross.norm() >= 0.5 * v0 && goal - M_PI < kRoundBottomAhead) {
    if (rate > kRoundBottomMinRate) round_bottom_left_ = true;
    if (round_bottom_left_) return false;
  }
  const double top = maxTiltAcceleration(*vehicle_, f_min, f_max, a);
  const double acc = settings_.saving_acceleration_fraction * top;
  const double dec = settings_.saving_deceleration_fraction * top;
  const double rev = std::max(settings_.saving_reversal_fraction * top, dec);
  if (!(acc > 0.0 && dec > 0.0)) return false;
  // Stopping where b3 stays above the horizon costs no thrust pointing down: come back.
  const double stop_angle = v0 * v0 / (2.0 * rev);
  const double horizon = 0.5 * M_PI;
  if (theta_t + stop_angle <= horizon) return false;
  // Otherwise choose the way with the shorter time below the horizon (where the thrust pushes
  // the vehicle down). Back: braking from the rate at the horizon, then speeding up from rest
  // back to it. On: along the circle, below the horizon from 3/2 pi to 1/2 pi before the goal,
  // speeding up from the present rate at acc (as the path's own profile does) to the cap and
  // braking at dec toward the goal. Planned at the present rate alone, a slow turn away near
  // upside down (1003-case sweep at a quarter of the gyro range, case 883: 157 deg, 2.7 rad/s
  // away) was stopped and brought back with the thrust pointing down, 4.89 m lost where the
  // floor optimum goes on round and loses 1.93 m.
  const double v_h =
      theta_t < horizon ? std::sqrt(std::max(0.0, v0 * v0 - 2.0 * rev * (horizon - theta_t))) : v0;
  const double back = v_h / rev + std::sqrt(2.0 * (theta_t + stop_angle - horizon) / acc);
  const double cap = tilt_rate_cap_;
  const double v = std::min(rate, cap);
  // Speeding up on [0, x_a], at the cap on [x_a, x_b], braking on [x_b, goal]; where speeding up
  // meets braking below the cap, x_a = x_b there.
  double x_a = (cap * cap - v * v) / (2.0 * acc);
  double x_b = std::max(0.0, goal - cap * cap / (2.0 * dec));
  if (x_a > x_b) {
    x_a = x_b = std::clamp((2.0 * dec * goal - v * v) / (2.0 * (acc + dec)), 0.0, goal);
  }
  const auto timeBetween = [&](double x0, double x1) {
    double t = 0.0;
    const double a0 = std::min(x0, x_a), a1 = std::min(x1, x_a);
    if (a1 > a0) t += (std::sqrt(v * v + 2.0 * acc * a1) - std::sqrt(v * v + 2.0 * acc * a0)) / acc;
    const double c0 = std::clamp(x0, x_a, x_b), c1 = std::clamp(x1, x_a, x_b);
    if (c1 > c0) t += (c1 - c0) / cap;
    const double b0 = std::max(x0, x_b);
    if (x1 > b0) t += std::sqrt(2.0 * (goal - b0) / dec) - std::sqrt(2.0 * (goal - x1) / dec);
    return t;
  };
  const double on = timeBetween(std::max(0.0, goal - 1.5 * M_PI), goal - 0.5 * M_PI);
  if (!(on < back)) return false;
  *round_axis = n;
  return true;
}

bool ReferenceGovernor::spinTarget(const Mat3& R, const Vec3& omega_B, double theta_t,
                                   const Vec3& a, const RotorVec& f_min, const RotorVec& f_max,
                                   GovernedReference* out) {
  const SpinTarget& sp = settings_.spin;
  const double spin = std::abs(omega_B.z());
  // Hysteresis, so noise at either threshold does not switch the references every step.
  spinning_ = sp.enabled && allRotorsWork(vehicle_->rotorCount(), f_min, f_max) &&
              (spinning_ ? spin > kSpinLeaveRate * sp.min_rate_rad_s &&
                               theta_t > sp.exit_angle_rad
                         : spin > sp.min_rate_rad_s && theta_t > sp.exit_angle_rad + kSpinBand);
  if (!spinning_) return false;
  // Along the plan's tilt: toward b3_d, and about the sticky axis near upside down.
  out->R_spin = R * so3::exp(std::min(theta_t, sp.step_rad) * a);
  out->omega_spin = Vec3(0.0, 0.0, omega_B.z());
  return true;
}

}  // namespace so3nmpc::nmpc
