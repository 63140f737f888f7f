#include "so3nmpc/sim/motors.hpp"

#include <algorithm>
#include <cmath>

namespace so3nmpc {

namespace {
double decayFactor(double h, double tau) { return tau > 0.0 ? std::exp(-h / tau) : 0.0; }
}  // namespace

MotorBank::MotorBank(const Vehicle& vehicle, double dt_s, bool dynamics)
    : n_(vehicle.rotorCount()),
      f_min_(vehicle.params().f_min_N),
      f_max_(vehicle.params().f_max_N),
      dynamics_(dynamics) {
  const double up = vehicle.params().motor_tau_up_s;
  const double down = vehicle.params().motor_tau_down_s;
  a_up_ = decayFactor(dt_s, up);
  a_down_ = decayFactor(dt_s, down);
  a_up_half_ = decayFactor(0.5 * dt_s, up);
  a_down_half_ = decayFactor(0.5 * dt_s, down);
  reset(RotorVec::Constant(n_, vehicle.hoverThrustPerRotor()));
}

void MotorBank::reset(const RotorVec& thrust_N) {
  f_ = thrust_N.cwiseMax(f_min_).cwiseMin(f_max_);
  command_ = f_;
  efficiency_ = RotorVec::Ones(n_);
}

void MotorBank::setCommand(const RotorVec& thrust_cmd_N) {
  for (int i = 0; i < n_; ++i) {
    const double c = thrust_cmd_N(i);
    if (std::isfinite(c)) command_(i) = std::clamp(c, f_min_, f_max_);
  }
}

double MotorBank::decay(int i, bool half) const {
  if (!dynamics_) return 0.0;
  const bool up = command_(i) > f_(i);
  return half ? (up ? a_up_half_ : a_down_half_) : (up ? a_up_ : a_down_);
}

void MotorBank::preview(RotorVec* now, RotorVec* half, RotorVec* full) const {
  now->resize(n_);
  half->resize(n_);
  full->resize(n_);
  for (int i = 0; i < n_; ++i) {
    const double c = command_(i);
    const double d = f_(i) - c;
    // Ideal rotors (no dynamics) deliver the command over the whole step.
    (*now)(i) = efficiency_(i) * (dynamics_ ? f_(i) : c);
    (*half)(i) = efficiency_(i) * (c + d * decay(i, true));
    (*full)(i) = efficiency_(i) * (c + d * decay(i, false));
  }
}

void MotorBank::step() {
  for (int i = 0; i < n_; ++i) {
    const double c = command_(i);
    f_(i) = c + (f_(i) - c) * decay(i, false);
  }
}

}  // namespace so3nmpc
