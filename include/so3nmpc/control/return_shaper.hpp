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
//
// Far from the goal (FarBlend, session 16) the cruise speed and a_max are blended toward faster
// ones, and a reference that has been far out brakes with the far acceleration all the way in
// (see step): from 25 m at rest the reference is within 1 m and slower than 0.5 m/s after 6.4 s
// at 10 m/s and 4.25 m/s^2 (3/4 of 30 deg's) beyond 10 m, instead of 8.7 s at 4 m/s and 1.56
// m/s^2 (3/4 of 12 deg's), so a sweep case thrown 25-30 m is home within its 10 s window.
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <string>

namespace so3nmpc {

/// How far out the faster way back applies: a weight that rises linearly from 0 at start_m to 1
/// at full_m of distance from the goal. start_m infinite: off (weight 0 everywhere).
struct FarBlend {
  double start_m = std::numeric_limits<double>::infinity();
  double full_m = std::numeric_limits<double>::infinity();
  bool on() const { return std::isfinite(start_m); }
  /// The weight at distance d [m], in [0, 1].
  double weight(double d) const;
  /// Its integral over [0, d] [m]: what a bound blended with the weight adds up to over d.
  double integral(double d) const;
};

/// Empty if usable (off, or 0 <= start_m < full_m, both finite), else a message naming the
/// field (prefixed with `prefix`) and value.
std::string validate(const FarBlend& b, const std::string& prefix);

struct ReturnShaperSettings {
  double cruise_speed_m_s = 4.0;
  double accel_m_s2 = 1.03;           ///< a_max (6 deg of tilt)
  double braking_accel_m_s2 = 5.66;   ///< 30 deg of tilt
  double excess_speed_m_s = 1.6;
  double jerk_m_s3 = 3.0;
  double velocity_gain_per_s = 3.0;   ///< k_v
  /// Far from the goal the cruise speed and a_max are blended toward these (by far's weight at
  /// the shaped reference's distance); the braking profile integrates the blended a_max, so it
  /// can still be braked all the way in.
  FarBlend far;
  double far_cruise_speed_m_s = 4.0;
  double far_accel_m_s2 = 1.03;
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
  /// a_max blended toward far_accel_m_s2 by far weight w.
  double accelFor(double w) const;

  ReturnShaperSettings s_;
  Vec2 d_ = Vec2::Zero(), u_ = Vec2::Zero(), w_ = Vec2::Zero(), j_ = Vec2::Zero();
  double far_w_ = 0.0;  ///< the largest far weight since the seed
};

}  // namespace so3nmpc
