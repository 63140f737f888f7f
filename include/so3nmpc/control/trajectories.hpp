#pragma once
// The references the paper's scenarios fly: a climbing spiral, a waypoint follower (the square),
// and a hover hold. Each gives position, velocity, acceleration, jerk, heading and heading rate;
// sample() never allocates.
#include <array>
#include <vector>

#include "so3nmpc/control/reference.hpp"
#include "so3nmpc/core/types.hpp"

namespace so3nmpc {

/// Heading along the horizontal velocity: yaw = atan2(v_y, v_x) and its rate
/// (v_x a_y - v_y a_x) / |v_xy|^2. Returns false (outputs untouched) when |v_xy| < min_speed,
/// where the direction of travel is not defined.
bool headingFromVelocity(const Vec3& v_W, const Vec3& a_W, double min_speed_m_s, double* yaw_rad,
                         double* yaw_rate_rad_s);

/// p(t) = offset + [r cos(w t), r sin(w t), c t] (the paper's spiral with r = 2 m,
/// w = 0.943 rad/s, c = 0.2 m/s), heading along the velocity.
struct SpiralSettings {
  double radius_m = 2.0;
  double angular_rate_rad_s = 0.943;  ///< negative flies clockwise
  double climb_rate_m_s = 0.2;
  /// Added to the paper's formula, whose start point [r, 0, 0] is on the ground.
  Vec3 offset_W = Vec3(0.0, 0.0, 1.0);
  double start_time_s = 0.0;  ///< t in the formula is t_s - start_time_s
};

class SpiralReference final : public ReferenceSource {
 public:
  /// Throws std::invalid_argument naming the field if radius <= 0, the angular rate is 0 or
  /// anything is not finite.
  explicit SpiralReference(const SpiralSettings& s = {});
  FlatReference sample(double t_s, const StateEstimate& x) override;
  /// The reference at t_s (stateless).
  FlatReference at(double t_s) const;
  const SpiralSettings& settings() const { return s_; }

 private:
  SpiralSettings s_;
};

/// A fixed hover set-point.
class HoldReference final : public ReferenceSource {
 public:
  /// Throws std::invalid_argument if p_W or yaw is not finite.
  explicit HoldReference(const Vec3& p_W, double yaw_rad = 0.0);
  FlatReference sample(double t_s, const StateEstimate& x) override;

 private:
  FlatReference ref_;
};

/// A quintic p(s), s in [0, T], from (p0, v0, a0) to (p1, 0, 0): the minimum-jerk rest-to-rest
/// profile when v0 = a0 = 0. Held at p1 for s > T and at p0 for s < 0.
class Quintic {
 public:
  Quintic() = default;
  Quintic(double p0, double v0, double a0, double p1, double duration_s);
  /// Value and derivatives 1..3 at s.
  void eval(double s, double* p, double* v, double* a, double* j) const;
  double duration() const { return T_; }

 private:
  std::array<double, 6> c_{};
  double T_ = 0.0;
};

struct WaypointSettings {
  std::vector<Vec3> corners_W;        ///< visited in order
  double acceptance_radius_m = 0.2;   ///< vehicle distance to the active corner that switches
  double max_speed_m_s = 1.0;         ///< bound on the smoothed set-point's speed
  double max_accel_m_s2 = 1.0;        ///< ... and acceleration (per segment, checked)
  double max_yaw_rate_rad_s = 1.0;
  double max_yaw_accel_rad_s2 = 2.0;
  bool loop = false;                  ///< after the last corner, continue with the first
};

/// Flies a list of corners. The commanded point is not the corner itself: when a corner becomes
/// active a quintic segment is planned from the set-point's current position, velocity and
/// acceleration to the corner at rest, with the shortest duration keeping speed and acceleration
/// within the limits, so the position loop sees a smooth, feasible reference instead of a 2 m
/// step. The next corner becomes active once the VEHICLE (the state estimate) is within the
/// acceptance radius of the active corner. Heading: a quintic turn, within the yaw-rate and
/// yaw-acceleration limits, to the direction from the set-point to the new corner.
/// The set-point starts at the vehicle's position and heading at the first sample after
/// construction or reset().
class WaypointReference final : public ReferenceSource {
 public:
  /// Throws std::invalid_argument naming the field for an empty or non-finite corner list or
  /// non-positive limits.
  explicit WaypointReference(WaypointSettings s);
  FlatReference sample(double t_s, const StateEstimate& x) override;
  void reset() override;

  /// Index of the corner being flown to.
  int activeCorner() const { return active_; }
  /// Number of corners reached so far (counts every lap when looping).
  int cornersReached() const { return reached_; }
  /// True once the last corner has been reached (never when looping).
  bool finished() const { return finished_; }
  const WaypointSettings& settings() const { return s_; }

 private:
  FlatReference evalAt(double t_s) const;
  void planTo(int corner, double t_s);

  WaypointSettings s_;
  bool started_ = false;
  bool finished_ = false;
  int active_ = 0;
  int reached_ = 0;
  double t0_ = 0.0;        ///< start of the position segment
  double t0_yaw_ = 0.0;    ///< start of the heading segment
  std::array<Quintic, 3> seg_;
  Quintic yaw_seg_;
};

}  // namespace so3nmpc
