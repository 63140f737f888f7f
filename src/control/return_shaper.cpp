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

std::string validate(const ReturnShaperSettings& s) {
  std::ostringstream e;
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
  return e.str();
}

ReturnShaper::ReturnShaper(const ReturnShaperSettings& s) : s_(s) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("ReturnShaper: " + err);
}

double ReturnShaper::speedToward(double dist) const {
  return std::min({s_.cruise_speed_m_s, kPositionGain * dist,
                   std::sqrt(2.0 * kBrakingShare * s_.accel_m_s2 * dist)});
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
  return s_.accel_m_s2 + (s_.braking_accel_m_s2 - s_.accel_m_s2) * f;
}

void ReturnShaper::seed(const Vec2& d, const Vec2& u, const Vec2& w) {
  j_.setZero();
  if (!(d.allFinite() && u.allFinite())) {  // nothing to shape from: at the goal
    d_.setZero();
    u_.setZero();
    w_.setZero();
    return;
  }
  d_ = d;
  u_ = u;
  w_ = w.allFinite() ? clipNorm(w, accelLimit(homeFrom(d), u, speedToward(d.norm())))
                      : Vec2(Vec2::Zero());
}

void ReturnShaper::step(double dt) {
  if (!(std::isfinite(dt) && dt > 0.0)) return;
  const double speed = speedToward(d_.norm());
  const Vec2 home = homeFrom(d_);
  const double a_lim = accelLimit(home, u_, speed);
  const Vec2 a_des = clipNorm(s_.velocity_gain_per_s * (speed * home - u_), a_lim);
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
