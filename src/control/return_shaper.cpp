#include "so3nmpc/control/return_shaper.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace so3nmpc {

namespace {

bool positive(double v) { return std::isfinite(v) && v > 0.0; }

/// v scaled down to norm at most n.
Eigen::Vector2d clipNorm(const Eigen::Vector2d& v, double n) {
  const double vn = v.norm();
  return vn > n ? Eigen::Vector2d(v * (n / vn)) : v;
}

}  // namespace

double FarBlend::weight(double d) const {
  if (!on() || !(d > start_m)) return 0.0;
  return d >= full_m ? 1.0 : (d - start_m) / (full_m - start_m);
}

double FarBlend::integral(double d) const {
  if (!on() || !(d > start_m)) return 0.0;
  const double ramp = full_m - start_m;
  if (d < full_m) return 0.5 * (d - start_m) * (d - start_m) / ramp;
  return 0.5 * ramp + (d - full_m);
}

std::string validate(const FarBlend& b, const std::string& prefix) {
  std::ostringstream e;
  if (std::isinf(b.start_m) && b.start_m > 0.0) return {};
  if (!(std::isfinite(b.start_m) && b.start_m >= 0.0))
    e << prefix << "start_m must be >= 0 (or .inf: off), got " << b.start_m;
  else if (!(std::isfinite(b.full_m) && b.full_m > b.start_m))
    e << prefix << "full_m must be finite and above " << prefix << "start_m = " << b.start_m
      << ", got " << b.full_m;
  return e.str();
}

std::string validate(const ReturnShaperSettings& s) {
  std::ostringstream e;
  if (const std::string far = validate(s.far, "far."); !far.empty()) return far;
  if (!positive(s.cruise_speed_m_s))
    e << "cruise_speed_m_s must be positive, got " << s.cruise_speed_m_s;
  else if (!positive(s.accel_m_s2))
    e << "accel_m_s2 must be positive, got " << s.accel_m_s2;
  else if (!(std::isfinite(s.braking_accel_m_s2) && s.braking_accel_m_s2 >= s.accel_m_s2))
    e << "braking_accel_m_s2 must be >= accel_m_s2 = " << s.accel_m_s2 << ", got "
      << s.braking_accel_m_s2;
  else if (!positive(s.excess_speed_m_s))
    e << "excess_speed_m_s must be positive, got " << s.excess_speed_m_s;
  else if (!positive(s.jerk_m_s3))
    e << "jerk_m_s3 must be positive, got " << s.jerk_m_s3;
  else if (!positive(s.velocity_gain_per_s))
    e << "velocity_gain_per_s must be positive, got " << s.velocity_gain_per_s;
  else if (!positive(s.far_cruise_speed_m_s))
    e << "far_cruise_speed_m_s must be positive, got " << s.far_cruise_speed_m_s;
  else if (!positive(s.far_accel_m_s2))
    e << "far_accel_m_s2 must be positive, got " << s.far_accel_m_s2;
  return e.str();
}

ReturnShaper::ReturnShaper(const ReturnShaperSettings& s) : s_(s) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("ReturnShaper: " + err);
}

double ReturnShaper::accelFor(double w) const {
  return s_.accel_m_s2 + (s_.far_accel_m_s2 - s_.accel_m_s2) * w;
}

double ReturnShaper::speedToward(double dist) const {
  const double w = s_.far.weight(dist);
  const double cruise = s_.cruise_speed_m_s + (s_.far_cruise_speed_m_s - s_.cruise_speed_m_s) * w;
  // v^2 / 2 = the braking share of the blended a_max integrated over the way in (the braking
  // itself may use more, see step).
  const double far_reach = (s_.far_accel_m_s2 - s_.accel_m_s2) * s_.far.integral(dist);
  return std::min({cruise, kPositionGain * dist,
                   std::sqrt(std::max(0.0, 2.0 * kBrakingShare * s_.accel_m_s2 * dist +
                                               2.0 * kBrakingShare * far_reach))});
}

double unwantedSpeed(const Eigen::Vector2d& velocity, const Eigen::Vector2d& home,
                     double wanted_speed) {
  const double toward = velocity.dot(home);
  const double sideways = (velocity - toward * home).norm();
  const double too_fast = std::max(0.0, toward - wanted_speed);
  const double away = std::max(0.0, -toward);
  return std::sqrt(too_fast * too_fast + away * away + sideways * sideways);
}

ReturnShaper::Vec2 ReturnShaper::homeFrom(const Vec2& d) {
  const double dist = d.norm();
  return dist > 1e-12 ? Vec2(-d / dist) : Vec2(Vec2::Zero());
}

double ReturnShaper::accelLimit(const Vec2& home, const Vec2& u, double speed) const {
  const double excess = unwantedSpeed(u, home, speed);
  const double f = std::clamp((excess - s_.excess_speed_m_s) / s_.excess_speed_m_s, 0.0, 1.0);
  const double a = accelFor(s_.far.weight(d_.norm()));
  return a + std::max(0.0, s_.braking_accel_m_s2 - a) * f;
}

void ReturnShaper::seed(const Vec2& d, const Vec2& u, const Vec2& w) {
  j_.setZero();
  if (!(d.allFinite() && u.allFinite())) {  // nothing to shape from: at the goal
    d_.setZero();
    u_.setZero();
    w_.setZero();
    far_w_ = 0.0;
    return;
  }
  d_ = d;
  u_ = u;
  far_w_ = s_.far.weight(d.norm());
  w_ = w.allFinite() ? clipNorm(w, accelLimit(homeFrom(d), u, speedToward(d.norm())))
                      : Vec2(Vec2::Zero());
}

void ReturnShaper::step(double dt) {
  if (!(std::isfinite(dt) && dt > 0.0)) return;
  const double speed = speedToward(d_.norm());
  const Vec2 home = homeFrom(d_);
  far_w_ = std::max(far_w_, s_.far.weight(d_.norm()));
  double a_lim = accelLimit(home, u_, speed);
  const Vec2 a_raw = s_.velocity_gain_per_s * (speed * home - u_);
  // Slowing down, a way back that has been far out keeps the far acceleration it reached all
  // the way in: the jerk-limited turn from speeding up at it leaves the reference above the
  // braking profile, and the near bound alone then carried it past the goal (from 25 m at
  // rest, a_max 1.03 / far 3.4 m/s^2: 1.25 m; from 15 m, 1.55 / 3.4: 0.4 m).
  if (a_raw.dot(u_) < 0.0)
    a_lim = std::max(a_lim, accelFor(far_w_));
  const Vec2 a_des = clipNorm(a_raw, a_lim);
  // Braking harder turns harder in proportion, so reaching (and leaving) the braking
  // acceleration takes no longer than reaching the cruise's.
  const double jerk_max =
      s_.jerk_m_s3 * std::max(1.0, std::max(a_lim, w_.norm()) / s_.accel_m_s2);
  j_ = clipNorm(kAccelerationGain * (a_des - w_), jerk_max);
  w_ += j_ * dt;
  u_ += w_ * dt;
  d_ += u_ * dt;
}

}  // namespace so3nmpc
