#include "so3nmpc/control/trajectories.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {
namespace {

void requireFinite(double v, const char* field) {
  if (!std::isfinite(v)) {
    std::ostringstream e;
    e << field << " must be finite, got " << v;
    throw std::invalid_argument(e.str());
  }
}
void requirePositive(double v, const char* field) {
  if (!(std::isfinite(v) && v > 0.0)) {
    std::ostringstream e;
    e << field << " must be a positive number, got " << v;
    throw std::invalid_argument(e.str());
  }
}

/// Rest-to-rest quintic over distance D: peak speed 15/8 D/T, peak acceleration 10/sqrt(3) D/T^2.
constexpr double kQuinticPeakSpeed = 1.875;
constexpr double kQuinticPeakAccel = 5.773502691896258;
/// Shortest segment: keeps the quintic's coefficients well scaled when a corner is very close.
constexpr double kMinSegment_s = 0.2;

}  // namespace

bool headingFromVelocity(const Vec3& v_W, const Vec3& a_W, double min_speed_m_s, double* yaw_rad,
                         double* yaw_rate_rad_s) {
  const double s2 = v_W.x() * v_W.x() + v_W.y() * v_W.y();
  if (!(std::isfinite(s2) && s2 >= min_speed_m_s * min_speed_m_s && s2 > 0.0)) return false;
  *yaw_rad = std::atan2(v_W.y(), v_W.x());
  *yaw_rate_rad_s = (v_W.x() * a_W.y() - v_W.y() * a_W.x()) / s2;
  return true;
}

// ---------------------------------------------------------------------------------------------
SpiralReference::SpiralReference(const SpiralSettings& s) : s_(s) {
  requirePositive(s.radius_m, "spiral.radius_m");
  requireFinite(s.angular_rate_rad_s, "spiral.angular_rate_rad_s");
  if (s.angular_rate_rad_s == 0.0)
    throw std::invalid_argument("spiral.angular_rate_rad_s must be non-zero");
  requireFinite(s.climb_rate_m_s, "spiral.climb_rate_m_s");
  requireFinite(s.start_time_s, "spiral.start_time_s");
  if (!s.offset_W.allFinite()) throw std::invalid_argument("spiral.offset_W must be finite");
}

FlatReference SpiralReference::sample(double t_s, const StateEstimate& /*x*/) { return at(t_s); }

FlatReference SpiralReference::at(double t_s) const {
  const double tau = t_s - s_.start_time_s;
  const double r = s_.radius_m, w = s_.angular_rate_rad_s;
  const double c = std::cos(w * tau), s = std::sin(w * tau);
  FlatReference ref;
  ref.p_W = s_.offset_W + Vec3(r * c, r * s, s_.climb_rate_m_s * tau);
  ref.v_W = Vec3(-r * w * s, r * w * c, s_.climb_rate_m_s);
  ref.a_W = Vec3(-r * w * w * c, -r * w * w * s, 0.0);
  ref.j_W = Vec3(r * w * w * w * s, -r * w * w * w * c, 0.0);
  // The horizontal speed is r |w| > 0 everywhere, so the heading is always defined.
  headingFromVelocity(ref.v_W, ref.a_W, 0.0, &ref.yaw_rad, &ref.yaw_rate_rad_s);
  return ref;
}

// ---------------------------------------------------------------------------------------------
HoldReference::HoldReference(const Vec3& p_W, double yaw_rad) {
  if (!p_W.allFinite()) throw std::invalid_argument("hold.p_W must be finite");
  requireFinite(yaw_rad, "hold.yaw_rad");
  ref_.p_W = p_W;
  ref_.yaw_rad = so3::wrapAngle(yaw_rad);
}

FlatReference HoldReference::sample(double /*t_s*/, const StateEstimate& /*x*/) { return ref_; }

// ---------------------------------------------------------------------------------------------
Quintic::Quintic(double p0, double v0, double a0, double p1, double duration_s) : T_(duration_s) {
  c_ = {p0, v0, 0.5 * a0, 0.0, 0.0, 0.0};
  if (!(duration_s > 0.0)) {
    c_ = {p1, 0.0, 0.0, 0.0, 0.0, 0.0};
    T_ = 0.0;
    return;
  }
  const double T = duration_s, d = p1 - p0;
  const double T2 = T * T, T3 = T2 * T;
  // End conditions p(T) = p1, p'(T) = p''(T) = 0.
  c_[3] = (20.0 * d - 12.0 * v0 * T - 3.0 * a0 * T2) / (2.0 * T3);
  c_[4] = (-30.0 * d + 16.0 * v0 * T + 3.0 * a0 * T2) / (2.0 * T3 * T);
  c_[5] = (12.0 * d - 6.0 * v0 * T - a0 * T2) / (2.0 * T3 * T2);
}

void Quintic::eval(double s, double* p, double* v, double* a, double* j) const {
  if (s >= T_) {
    // Past the end the segment rests at p1; v = a = 0 there by construction, and the jerk
    // step at T is the profile's own.
    s = T_;
    const auto& c = c_;
    *p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    *v = *a = *j = 0.0;
    return;
  }
  if (s < 0.0) {
    *p = c_[0];
    *v = *a = *j = 0.0;
    return;
  }
  const auto& c = c_;
  *p = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
  *v = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
  *a = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
  *j = 6.0 * c[3] + s * (24.0 * c[4] + s * 60.0 * c[5]);
}

// ---------------------------------------------------------------------------------------------
WaypointReference::WaypointReference(WaypointSettings s) : s_(std::move(s)) {
  if (s_.corners_W.empty()) throw std::invalid_argument("waypoints.corners_W must not be empty");
  for (std::size_t i = 0; i < s_.corners_W.size(); ++i) {
    if (!s_.corners_W[i].allFinite())
      throw std::invalid_argument("waypoints.corners_W[" + std::to_string(i) +
                                  "] must be finite");
  }
  requirePositive(s_.acceptance_radius_m, "waypoints.acceptance_radius_m");
  requirePositive(s_.max_speed_m_s, "waypoints.max_speed_m_s");
  requirePositive(s_.max_accel_m_s2, "waypoints.max_accel_m_s2");
  requirePositive(s_.max_yaw_rate_rad_s, "waypoints.max_yaw_rate_rad_s");
  requirePositive(s_.max_yaw_accel_rad_s2, "waypoints.max_yaw_accel_rad_s2");
}

void WaypointReference::reset() {
  started_ = false;
  finished_ = false;
  active_ = 0;
  reached_ = 0;
}

FlatReference WaypointReference::evalAt(double t_s) const {
  FlatReference r;
  for (int k = 0; k < 3; ++k)
    seg_[static_cast<std::size_t>(k)].eval(t_s - t0_, &r.p_W(k), &r.v_W(k), &r.a_W(k), &r.j_W(k));
  double yaw, yaw_rate, yaw_acc, yaw_jerk;
  yaw_seg_.eval(t_s - t0_yaw_, &yaw, &yaw_rate, &yaw_acc, &yaw_jerk);
  r.yaw_rad = so3::wrapAngle(yaw);
  r.yaw_rate_rad_s = yaw_rate;
  return r;
}

void WaypointReference::planTo(int corner, double t_s) {
  // Current set-point state: the new segments start from it, so p, v and a stay continuous.
  Vec3 p, v, a, j;
  for (int k = 0; k < 3; ++k)
    seg_[static_cast<std::size_t>(k)].eval(t_s - t0_, &p(k), &v(k), &a(k), &j(k));
  double yaw, yaw_rate, yaw_acc, yaw_jerk;
  yaw_seg_.eval(t_s - t0_yaw_, &yaw, &yaw_rate, &yaw_acc, &yaw_jerk);

  const Vec3 target = s_.corners_W[static_cast<std::size_t>(corner)];
  const Vec3 d = target - p;
  const double D = d.norm();
  double T = std::max({kMinSegment_s, kQuinticPeakSpeed * D / s_.max_speed_m_s,
                       std::sqrt(kQuinticPeakAccel * D / s_.max_accel_m_s2)});
  // A moving start (switching before the set-point came to rest) can exceed the rest-to-rest
  // peaks: lengthen the segment until sampled speed and acceleration are within the limits.
  for (int attempt = 0; attempt < 60; ++attempt) {
    for (int k = 0; k < 3; ++k)
      seg_[static_cast<std::size_t>(k)] = Quintic(p(k), v(k), a(k), target(k), T);
    double vmax = 0.0, amax = 0.0;
    constexpr int kChecks = 64;
    for (int i = 0; i <= kChecks; ++i) {
      Vec3 pi, vi, ai, ji;
      for (int k = 0; k < 3; ++k)
        seg_[static_cast<std::size_t>(k)].eval(T * i / kChecks, &pi(k), &vi(k), &ai(k), &ji(k));
      vmax = std::max(vmax, vi.norm());
      amax = std::max(amax, ai.norm());
    }
    if (vmax <= s_.max_speed_m_s * (1.0 + 1e-6) && amax <= s_.max_accel_m_s2 * (1.0 + 1e-6))
      break;
    T *= 1.15;
  }
  t0_ = t_s;

  // Heading: toward the corner along the horizontal direction of travel; a corner straight above
  // or below keeps the heading the current turn was going to.
  double yaw_target, end_v, end_a, end_j;
  yaw_seg_.eval(yaw_seg_.duration(), &yaw_target, &end_v, &end_a, &end_j);
  if (std::hypot(d.x(), d.y()) > 1e-3) yaw_target = std::atan2(d.y(), d.x());
  const double dyaw = so3::wrapAngle(yaw_target - yaw);
  double Ty = std::max({kMinSegment_s, kQuinticPeakSpeed * std::abs(dyaw) / s_.max_yaw_rate_rad_s,
                        std::sqrt(kQuinticPeakAccel * std::abs(dyaw) / s_.max_yaw_accel_rad_s2)});
  for (int attempt = 0; attempt < 60; ++attempt) {
    yaw_seg_ = Quintic(yaw, yaw_rate, yaw_acc, yaw + dyaw, Ty);
    double rmax = 0.0, amax = 0.0;
    constexpr int kChecks = 64;
    for (int i = 0; i <= kChecks; ++i) {
      double pi, vi, ai, ji;
      yaw_seg_.eval(Ty * i / kChecks, &pi, &vi, &ai, &ji);
      rmax = std::max(rmax, std::abs(vi));
      amax = std::max(amax, std::abs(ai));
    }
    if (rmax <= s_.max_yaw_rate_rad_s * (1.0 + 1e-6) &&
        amax <= s_.max_yaw_accel_rad_s2 * (1.0 + 1e-6))
      break;
    Ty *= 1.15;
  }
  t0_yaw_ = t_s;
}

FlatReference WaypointReference::sample(double t_s, const StateEstimate& x) {
  if (!started_) {
    started_ = true;
    const Vec3 p0 = x.p_W.allFinite() ? x.p_W : s_.corners_W.front();
    const double yaw0 = x.R_WB.allFinite() ? so3::heading(x.R_WB) : 0.0;
    for (int k = 0; k < 3; ++k) seg_[static_cast<std::size_t>(k)] = Quintic(p0(k), 0, 0, p0(k), 0);
    yaw_seg_ = Quintic(yaw0, 0.0, 0.0, yaw0, 0.0);
    t0_ = t0_yaw_ = t_s;
    active_ = 0;
    planTo(0, t_s);
  }
  const Vec3& corner = s_.corners_W[static_cast<std::size_t>(active_)];
  // One switch per sample at most: a NaN estimate compares false and never switches.
  if (!finished_ && (x.p_W - corner).norm() <= s_.acceptance_radius_m) {
    ++reached_;
    const int n = static_cast<int>(s_.corners_W.size());
    if (active_ + 1 < n || s_.loop) {
      active_ = (active_ + 1) % n;
      planTo(active_, t_s);
    } else {
      finished_ = true;
    }
  }
  return evalAt(t_s);
}

}  // namespace so3nmpc
