#pragma once
// The way back to the reference after the vehicle was thrown off it (a flip, a sweep case, a
// push): a horizontal reference of its own, seeded at the vehicle's position, velocity and
// commanded acceleration, that flies to the real reference with bounded speed, acceleration
// and jerk. The position LQR tracks it with small errors instead of meeting a metres-large
// error head-on.
//
// Why. The LQR's own answer to a large error is fast: entering its linear range (1 m) at the
// return speed (1.6 m/s) it turns the tilt at ~1.3 rad/s (jerk K_pos v ~ 13 m/s^3), and the flip
// of flip_recovery then no longer counts as recovered (|omega| < 0.5 rad/s from then on). A
// rate limit on the LQR's output instead puts a lag inside the loop and makes it limit-cycle
// (measured: 7-9 of 103 sweep cases never come to rest). Shaping the reference keeps the loop
// as it is and gives the attitude loop a tilt that turns at about jerk / g (0.3 rad/s at the
// default 3 m/s^3 while cruising; more while braking hard, see below), with that rate fed
// forward by differential flatness.
//
// The shaper works on the offset d = p_r - p_goal (and its rates u, w), so a moving goal is
// followed: per step
//   speed  = min(cruise, k_p |d|, sqrt(2 (0.8 a_max) |d|))     toward the goal,
//   a_des  = k_v (speed (-d/|d|) - u),   |a_des| <= a_lim,
//   jerk   = k_a (a_des - w),            |jerk|  <= jerk_max,
// integrated semi-implicitly. Linear near the goal: s^3 + k_a s^2 + k_a k_v s + k_a k_v k_p
// with k_p = 0.6, k_v = 3, k_a = 6 has poles -0.78 and -2.6 +- 2.7i rad/s (damping 0.7, no
// overshoot of note: under 10 cm after 20 m at 4 m/s, tested). The braking profile plans with
// 0.8 a_max so the jerk-limited turn from speeding up to braking fits. a_lim is a_max, raised toward
// braking_accel while the offset's velocity is faster than the way back wants (too fast toward
// the goal, away from it or sideways) by more than excess_speed (fully at twice that): a
// vehicle thrown at 10 m/s brakes instead of sliding 30 m. The jerk bound grows with the
// acceleration bound in use (and the acceleration there is), up to braking / a_max times
// jerk_max, so reaching or leaving the braking acceleration takes no longer than reaching a_max:
// while braking hard the tilt turns faster than jerk_max / g (~1 rad/s from the flip's 2.6 m/s
// sideways). (Measured on flip_recovery without the governor's coast: raising the braking only
// from 2 excess_speed keeps the tilt under 7 deg, level 0.56 s after the flip, but the vehicle
// goes 5.0 m off (max_position_error_m) instead of 3.4 m, level 0.95 s after it; from
// 0.5 excess_speed 2.5 m and 1.38 s. With the coast, on by default, the overshoot past level
// brakes most of the sideways speed: 2.2 m, 1.08 s.)
#include <Eigen/Core>
#include <string>

namespace so3nmpc {

struct ReturnShaperSettings {
  double cruise_speed_m_s = 4.0;
  double accel_m_s2 = 1.03;           ///< a_max (6 deg of tilt)
  double braking_accel_m_s2 = 5.66;   ///< 30 deg of tilt
  double excess_speed_m_s = 1.6;
  double jerk_m_s3 = 3.0;
  double velocity_gain_per_s = 3.0;   ///< k_v
};

/// Empty if usable, else a message naming the field and value.
std::string validate(const ReturnShaperSettings& s);

/// The part of a horizontal `velocity` a way back along unit `home` at `wanted_speed` does not
/// want: what is too fast toward home, away from it, or sideways (its norm) [m/s]. Shared with
/// the position loop's cruise law, which brakes it the same way.
double unwantedSpeed(const Eigen::Vector2d& velocity, const Eigen::Vector2d& home,
                     double wanted_speed);

class ReturnShaper {
 public:
  using Vec2 = Eigen::Vector2d;
  static constexpr double kPositionGain = 0.6;      ///< k_p [1/s]
  static constexpr double kAccelerationGain = 6.0;  ///< k_a [1/s]
  static constexpr double kBrakingShare = 0.8;

  /// Throws std::invalid_argument naming the bad field.
  explicit ReturnShaper(const ReturnShaperSettings& s = {});

  /// Start from offset d, velocity u and acceleration w relative to the goal; w is cut to the
  /// acceleration limit that applies there.
  void seed(const Vec2& d, const Vec2& u, const Vec2& w);
  /// Advance by dt [s] (non-positive or non-finite: no change).
  void step(double dt);

  const Vec2& offset() const { return d_; }
  const Vec2& velocity() const { return u_; }
  const Vec2& acceleration() const { return w_; }
  /// The jerk of the last step.
  const Vec2& jerk() const { return j_; }
  const ReturnShaperSettings& settings() const { return s_; }

 private:
  /// The acceleration bound for velocity u on the way `home` (unit, or zero at the goal) at
  /// `speed`.
  double accelLimit(const Vec2& home, const Vec2& u, double speed) const;
  /// Unit vector from offset d to the goal (zero at the goal).
  static Vec2 homeFrom(const Vec2& d);
  double speedToward(double dist) const;

  ReturnShaperSettings s_;
  Vec2 d_ = Vec2::Zero(), u_ = Vec2::Zero(), w_ = Vec2::Zero(), j_ = Vec2::Zero();
};

}  // namespace so3nmpc
