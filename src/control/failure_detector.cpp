#include "so3nmpc/control/failure_detector.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace so3nmpc {

std::string validate(const FailureDetectorSettings& s) {
  std::ostringstream e;
  if (!(std::isfinite(s.filter_time_constant_s) && s.filter_time_constant_s >= 0.0))
    e << "filter_time_constant_s must be >= 0, got " << s.filter_time_constant_s;
  else if (!(std::isfinite(s.loss_threshold_N) && s.loss_threshold_N > 0.0))
    e << "loss_threshold_N must be positive, got " << s.loss_threshold_N;
  else if (!(std::isfinite(s.min_fit) && s.min_fit >= 0.0 && s.min_fit <= 1.0))
    e << "min_fit must be in [0, 1], got " << s.min_fit;
  else if (!(std::isfinite(s.hold_time_s) && s.hold_time_s >= 0.0))
    e << "hold_time_s must be >= 0, got " << s.hold_time_s;
  else if (!(std::isfinite(s.max_dt_s) && s.max_dt_s > 0.0))
    e << "max_dt_s must be positive, got " << s.max_dt_s;
  else if (!(std::isfinite(s.warmup_s) && s.warmup_s >= 0.0))
    e << "warmup_s must be >= 0, got " << s.warmup_s;
  return e.str();
}

RotorFailureDetector::RotorFailureDetector(const Vehicle& vehicle,
                                           const FailureDetectorSettings& s)
    : s_(s),
      n_(vehicle.rotorCount()),
      f_min_(vehicle.params().f_min_N),
      f_max_(vehicle.params().f_max_N),
      tau_up_(vehicle.params().motor_tau_up_s),
      tau_down_(vehicle.params().motor_tau_down_s),
      J_(vehicle.inertia()),
      J_inv_(vehicle.inertiaInverse()),
      M_(vehicle.momentAllocation()),
      t_detect_(std::numeric_limits<double>::quiet_NaN()) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("failure_detector: " + err);
  C_ = J_inv_ * M_;
  c_norm2_ = C_.colwise().squaredNorm().transpose();
  for (int i = 0; i < n_; ++i) {
    if (!(c_norm2_(i) > 0.0))
      throw std::invalid_argument("failure_detector: rotor " + std::to_string(i) +
                                  " produces no moment, so its loss cannot be seen in the rates");
  }
  f_model_ = RotorVec::Zero(n_);
  f_cmd_ = RotorVec::Zero(n_);
  loss_ = RotorVec::Zero(n_);
}

void RotorFailureDetector::reset() {
  have_prev_ = false;
  r_filt_.setZero();
  loss_.setZero();
  candidate_ = -1;
  failed_ = -1;
  t_detect_ = std::numeric_limits<double>::quiet_NaN();
}

int RotorFailureDetector::update(const StateEstimate& x, const RotorVec& thrust_cmd_N) {
  if (thrust_cmd_N.size() != n_ || !thrust_cmd_N.allFinite() || !x.omega_B.allFinite() ||
      !std::isfinite(x.t_s)) {
    have_prev_ = false;
    return failed_;
  }
  const double dt = x.t_s - t_prev_;
  if (!have_prev_ || !(dt > 0.0 && dt <= s_.max_dt_s)) {
    // (Re)start: the motors are assumed to be where they were told to be.
    f_model_ = thrust_cmd_N.cwiseMax(f_min_).cwiseMin(f_max_);
    if (failed_ >= 0) f_model_(failed_) = 0.0;
    r_filt_.setZero();
    candidate_ = -1;
    t_start_ = x.t_s;
  } else {
    // Mean delivered thrust over the interval with the command held: for f_dot = (c - f)/tau,
    // f(s) = c + (f0 - c) e^(-s/tau) with mean c + (f0 - c) (tau/dt) (1 - e^(-dt/tau)).
    RotorVec f_avg(n_);
    for (int i = 0; i < n_; ++i) {
      const double c = f_cmd_(i), f0 = f_model_(i);
      const double tau = c > f0 ? tau_up_ : tau_down_;
      if (!s_.model_motor_lag || tau <= 0.0) {
        f_avg(i) = c;
        f_model_(i) = c;
      } else {
        const double e = std::exp(-dt / tau);
        f_avg(i) = c + (f0 - c) * (tau / dt) * (1.0 - e);
        f_model_(i) = c + (f0 - c) * e;
      }
    }
    if (failed_ >= 0) f_avg(failed_) = f_model_(failed_) = 0.0;
    const Vec3 w = 0.5 * (x.omega_B + omega_prev_);
    const Vec3 alpha_meas = (x.omega_B - omega_prev_) / dt;
    const Vec3 alpha_model = J_inv_ * (M_ * f_avg - w.cross(J_ * w));
    const Vec3 r = alpha_meas - alpha_model;
    const double beta =
        s_.filter_time_constant_s > 0.0 ? 1.0 - std::exp(-dt / s_.filter_time_constant_s) : 1.0;
    r_filt_ += beta * (r - r_filt_);
    evaluate(x.t_s);
  }
  f_cmd_ = thrust_cmd_N.cwiseMax(f_min_).cwiseMin(f_max_);
  omega_prev_ = x.omega_B;
  t_prev_ = x.t_s;
  have_prev_ = true;
  return failed_;
}

void RotorFailureDetector::evaluate(double t_s) {
  const double r2 = r_filt_.squaredNorm();
  int best = -1;
  double best_fit = 0.0;
  for (int i = 0; i < n_; ++i) {
    const double proj = C_.col(i).dot(r_filt_);
    loss_(i) = -proj / c_norm2_(i);
    const double fit = r2 > 0.0 ? proj * proj / (c_norm2_(i) * r2) : 0.0;
    if (loss_(i) >= s_.loss_threshold_N && fit > best_fit) {
      best = i;
      best_fit = fit;
    }
  }
  if (failed_ >= 0) return;
  if (best < 0 || best_fit < s_.min_fit || t_s - t_start_ < s_.warmup_s) {
    candidate_ = -1;
    return;
  }
  if (best != candidate_) {
    candidate_ = best;
    candidate_since_ = t_s;
  }
  if (t_s - candidate_since_ >= s_.hold_time_s - 1e-9) {
    failed_ = candidate_;
    t_detect_ = t_s;
  }
}

}  // namespace so3nmpc
