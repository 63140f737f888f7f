#include "so3nmpc/control/position_lqr.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "so3nmpc/control/flatness.hpp"
#include "so3nmpc/control/lqr.hpp"
#include "so3nmpc/control/rotor_drag.hpp"
#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {
namespace {

bool finiteInRange(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

std::string checkAxis(const AxisLqrWeights& w, const char* axis) {
  std::ostringstream e;
  if (!(std::isfinite(w.q_int) && w.q_int > 0.0))
    e << axis << ".q_int must be positive (the integral state needs a cost to be stabilised), got "
      << w.q_int;
  else if (!(std::isfinite(w.q_pos) && w.q_pos >= 0.0))
    e << axis << ".q_pos must be >= 0, got " << w.q_pos;
  else if (!(std::isfinite(w.q_vel) && w.q_vel >= 0.0))
    e << axis << ".q_vel must be >= 0, got " << w.q_vel;
  else if (!(std::isfinite(w.r) && w.r > 0.0))
    e << axis << ".r must be positive, got " << w.r;
  return e.str();
}

bool finite(const FlatReference& r) {
  return r.p_W.allFinite() && r.v_W.allFinite() && r.a_W.allFinite() && r.j_W.allFinite() &&
         std::isfinite(r.yaw_rad) && std::isfinite(r.yaw_rate_rad_s);
}

}  // namespace

std::string validate(const PositionLqrSettings& s) {
  std::string e = checkAxis(s.xy, "xy");
  if (e.empty()) e = checkAxis(s.z, "z");
  if (!e.empty()) return e;
  std::ostringstream o;
  if (!(std::isfinite(s.max_tilt_rad) && s.max_tilt_rad > 0.0 && s.max_tilt_rad < 0.5 * M_PI))
    o << "max_tilt_rad must be in (0, pi/2), got " << s.max_tilt_rad;
  else if (!finiteInRange(s.thrust_margin, 0.0, 0.9))
    o << "thrust_margin must be in [0, 0.9], got " << s.thrust_margin;
  else if (!finiteInRange(s.min_thrust_fraction, 0.0, 1.0) || s.min_thrust_fraction == 1.0)
    o << "min_thrust_fraction must be in [0, 1), got " << s.min_thrust_fraction;
  else if (!(std::isfinite(s.max_integral_accel_m_s2) && s.max_integral_accel_m_s2 >= 0.0))
    o << "max_integral_accel_m_s2 must be >= 0, got " << s.max_integral_accel_m_s2;
  else if (!(s.integral_band_m > 0.0))
    o << "integral_band_m must be positive, got " << s.integral_band_m;
  else if (!(std::isfinite(s.max_dt_s) && s.max_dt_s > 0.0))
    o << "max_dt_s must be positive, got " << s.max_dt_s;
  else if (!(s.max_position_error_m > 0.0))
    o << "max_position_error_m must be positive, got " << s.max_position_error_m;
  else if (!(std::isfinite(s.max_feedback_tilt_rad) && s.max_feedback_tilt_rad > 0.0))
    o << "max_feedback_tilt_rad must be positive, got " << s.max_feedback_tilt_rad;
  else if (!(std::isfinite(s.max_braking_tilt_rad) && s.max_braking_tilt_rad > 0.0 &&
             s.max_braking_tilt_rad < 0.5 * M_PI))
    o << "max_braking_tilt_rad must be in (0, pi/2), got " << s.max_braking_tilt_rad;
  else if (!(std::isfinite(s.return_speed_m_s) && s.return_speed_m_s >= 0.0))
    o << "return_speed_m_s must be finite and >= 0, got " << s.return_speed_m_s;
  else if (!(std::isfinite(s.return_gain_per_s) && s.return_gain_per_s > 0.0))
    o << "return_gain_per_s must be positive, got " << s.return_gain_per_s;
  else if (!(std::isfinite(s.return_jerk_m_s3) && s.return_jerk_m_s3 >= 0.0))
    o << "return_jerk_m_s3 must be finite and >= 0, got " << s.return_jerk_m_s3;
  else if (const std::string far = validate(s.far_return, "far_return_"); !far.empty())
    o << far;
  else if (!(std::isfinite(s.far_return_tilt_rad) && s.far_return_tilt_rad > 0.0 &&
             s.far_return_tilt_rad < 0.5 * M_PI))
    o << "far_return_tilt_rad must be in (0, pi/2), got " << s.far_return_tilt_rad;
  else if (!(std::isfinite(s.far_return_speed_m_s) && s.far_return_speed_m_s > 0.0))
    o << "far_return_speed_m_s must be positive, got " << s.far_return_speed_m_s;
  else if (!finiteInRange(s.braking_thrust_floor, 0.0, 1.0))
    o << "braking_thrust_floor must be in [0, 1], got " << s.braking_thrust_floor;
  return o.str();
}

Vec3 ThrustEnvelope::saturate(const Vec3& T_N, bool* vertical_limited,
                              bool* horizontal_limited) const {
  Vec3 T = T_N;
  *vertical_limited = false;
  *horizontal_limited = false;
  if (T.z() < min_thrust_N) {
    T.z() = min_thrust_N;
    *vertical_limited = true;
  } else if (T.z() > max_thrust_N) {
    T.z() = max_thrust_N;
    *vertical_limited = true;
  }
  const double h = std::hypot(T.x(), T.y());
  const double h_max = std::min(T.z() * std::tan(max_tilt_rad),
                                std::sqrt(std::max(0.0, max_thrust_N * max_thrust_N - T.z() * T.z())));
  if (h > h_max) {
    const double k = h > 0.0 ? h_max / h : 0.0;
    T.x() *= k;
    T.y() *= k;
    *horizontal_limited = true;
  }
  return T;
}

std::string ThrustEnvelope::violation(const Vec3& a_W) const {
  const Vec3 T = mass_kg * (a_W + kGravity * Vec3::UnitZ());
  const double rel = 1e-9;
  std::ostringstream e;
  if (!T.allFinite()) {
    e << "acceleration is not finite";
  } else if (T.z() < min_thrust_N * (1.0 - rel)) {
    e << "vertical acceleration " << a_W.z() << " m/s^2 needs a vertical thrust of " << T.z()
      << " N, below the minimum " << min_thrust_N << " N";
  } else if (T.norm() > max_thrust_N * (1.0 + rel)) {
    e << "|a + g e3| = " << (a_W + kGravity * Vec3::UnitZ()).norm() << " m/s^2 needs a thrust of "
      << T.norm() << " N, above the limit " << max_thrust_N << " N";
  } else {
    const double tilt = std::atan2(std::hypot(T.x(), T.y()), T.z());
    if (tilt > max_tilt_rad * (1.0 + rel))
      e << "horizontal acceleration " << std::hypot(a_W.x(), a_W.y()) << " m/s^2 needs a tilt of "
        << tilt * 180.0 / M_PI << " deg, above the limit " << max_tilt_rad * 180.0 / M_PI
        << " deg";
  }
  return e.str();
}

ThrustEnvelope thrustEnvelope(const Vehicle& vehicle, const PositionLqrSettings& s,
                              int usable_rotors) {
  ThrustEnvelope env;
  env.mass_kg = vehicle.mass();
  env.min_thrust_N = s.min_thrust_fraction * vehicle.mass() * kGravity;
  env.max_thrust_N = usable_rotors * vehicle.params().f_max_N * (1.0 - s.thrust_margin);
  env.max_tilt_rad = s.max_tilt_rad;
  return env;
}

Eigen::RowVector3d axisLqrGain(const AxisLqrWeights& w) {
  // x = [xi, e_p, e_v]: xi_dot = e_p, e_p_dot = e_v, e_v_dot = u.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3);
  A(0, 1) = 1.0;
  A(1, 2) = 1.0;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(3, 1);
  B(2, 0) = 1.0;
  const Eigen::MatrixXd Q = Eigen::Vector3d(w.q_int, w.q_pos, w.q_vel).asDiagonal();
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, w.r);
  return solveContinuousLqr(A, B, Q, R).K.row(0);
}

PositionLqrController::PositionLqrController(const Vehicle& vehicle,
                                             const PositionLqrSettings& settings)
    : s_(settings),
      mass_kg_(vehicle.mass()),
      omega_max_(vehicle.params().omega_max_rad_s),
      rotors_(vehicle.rotorCount()),
      f_max_N_(vehicle.params().f_max_N) {
  const std::string err = validate(settings);
  if (!err.empty()) throw std::invalid_argument("position_lqr: " + err);
  for (int i = 0; i < kMaxRotors; ++i)
    opposite_[static_cast<std::size_t>(i)] = i < rotors_ ? vehicle.oppositeRotor(i) : i;
  K_.row(0) = axisLqrGain(s_.xy);
  K_.row(1) = K_.row(0);
  K_.row(2) = axisLqrGain(s_.z);
  for (int k = 0; k < 3; ++k) integral_limit_(k) = s_.max_integral_accel_m_s2 / K_(k, 0);
  envelope_ = thrustEnvelope(vehicle, s_, rotors_);
  if (s_.rotor_drag_feedforward) drag_per_mass_ = linearRotorDragPerMass(vehicle);
  v_back_ = K_(0, 1) / K_(0, 2) * s_.max_position_error_m;
  shaping_ = s_.return_jerk_m_s3 > 0.0 && std::isfinite(s_.max_position_error_m) &&
             s_.return_speed_m_s > 0.0 && v_back_ > 0.0 && std::isfinite(v_back_);
  if (shaping_) {
    ReturnShaperSettings r;
    r.cruise_speed_m_s = s_.return_speed_m_s;
    const double tilt = std::min(s_.max_feedback_tilt_rad, s_.max_tilt_rad);
    // Three quarters of the feedback tilt's acceleration: the feedback on top then keeps the
    // tilt under 10 deg (measured with an 8 deg feedback tilt, 103-case sweep: 77 home; at the
    // full 8 deg, 74, more of them still too fast at the end of the window).
    r.accel_m_s2 = 0.75 * kGravity * std::tan(tilt);
    r.braking_accel_m_s2 =
        kGravity * std::tan(std::max(tilt, std::min(s_.max_braking_tilt_rad, s_.max_tilt_rad)));
    r.excess_speed_m_s = v_back_;
    r.jerk_m_s3 = s_.return_jerk_m_s3;
    r.velocity_gain_per_s = s_.return_gain_per_s;
    r.far = s_.far_return;
    // Far out never slower than near (as the feedback tilt's blend, below).
    r.far_cruise_speed_m_s = std::max(s_.far_return_speed_m_s, s_.return_speed_m_s);
    r.far_accel_m_s2 =
        std::max(r.accel_m_s2,
                 0.75 * kGravity * std::tan(std::min(s_.far_return_tilt_rad, s_.max_tilt_rad)));
    shaper_ = ReturnShaper(r);
  }
  if (!(envelope_.max_thrust_N > mass_kg_ * kGravity)) {
    std::ostringstream e;
    e << "position_lqr: thrust_margin " << s_.thrust_margin << " leaves " << envelope_.max_thrust_N
      << " N, not more than the weight " << mass_kg_ * kGravity << " N";
    throw std::invalid_argument(e.str());
  }
}

FlatReference PositionLqrController::trackedReference(const StateEstimate& x,
                                                     const FlatReference& ref, double dt) {
  if (!shaping_) return ref;
  using Vec2 = Eigen::Vector2d;
  const Vec2 off_p = x.p_W.head<2>() - ref.p_W.head<2>();
  const Vec2 off_v = x.v_W.head<2>() - ref.v_W.head<2>();
  // The acceleration the vehicle has: the last thrust along the body's b3 (the last command may
  // point elsewhere while the attitude loop flies a recovery).
  const double thrust_per_mass = (a_cmd_ + kGravity * Vec3::UnitZ()).norm();
  const Vec2 off_a = thrust_per_mass * x.R_WB.col(2).head<2>() - ref.a_W.head<2>();
  if (returning_ && !inner_followed_) {
    // The attitude loop flies a path of its own (a recovery, possibly seconds of spinning down a
    // yaw rate): the clipped law brakes meanwhile, and the shaped way back starts again from
    // the vehicle once the attitude loop follows this loop's target.
    returning_ = false;
  } else if (returning_) {
    shaper_.step(dt);
    // The shaped reference stays with the vehicle: once the vehicle is off it, it starts again
    // from the vehicle, or hands over to the linear law if the vehicle is already close.
    if ((off_p - shaper_.offset()).norm() > 0.5 * s_.max_position_error_m ||
        (off_v - shaper_.velocity()).norm() > v_back_) {
      shaper_.seed(off_p, off_v, off_a);
      // Already within the clip radius: the linear law's range.
      if (off_p.norm() <= s_.max_position_error_m) returning_ = false;
    }
    // Home: once the LQR's command on the shaped reference and on the real one differ by less
    // than 0.05 m/s^2 (0.3 deg of tilt), hand the real one back.
    const double gap = K_(0, 1) * shaper_.offset().norm() + K_(0, 2) * shaper_.velocity().norm() +
                       shaper_.acceleration().norm();
    if (gap < 0.05) returning_ = false;
  } else if (inner_followed_ &&
             (off_p.norm() > s_.max_position_error_m ||
              (!followed_before_ && (off_p.norm() > 0.1 || off_v.norm() > 0.3)))) {
    // Far off, or handed back by a recovery of the attitude loop off the reference: inside the
    // clip radius too the LQR would meet that error head-on (measured: a noisy flip left 0.9 m
    // off at 1.7 m/s turned the thrust at 1.2 rad/s).
    returning_ = true;
    shaper_.seed(off_p, off_v, off_a);
  }
  followed_before_ = inner_followed_;
  if (!returning_) return ref;
  FlatReference r = ref;
  r.p_W.head<2>() += shaper_.offset();
  r.v_W.head<2>() += shaper_.velocity();
  r.a_W.head<2>() += shaper_.acceleration();
  r.j_W.head<2>() += shaper_.jerk();
  return r;
}

AttitudeTarget PositionLqrController::update(const StateEstimate& x, const FlatReference& goal) {
  AttitudeTarget target;
  target.free_heading = headingFree();
  const bool state_ok = std::isfinite(x.t_s) && x.p_W.allFinite() && x.v_W.allFinite() &&
                        x.R_WB.allFinite() && x.omega_B.allFinite();
  if (!state_ok || !finite(goal)) {
    // Level at the current (or reference) heading with hover thrust: the least surprising
    // command when nothing can be trusted; the integrators keep their values.
    const double psi = x.R_WB.allFinite() ? so3::heading(x.R_WB)
                                          : (std::isfinite(goal.yaw_rad) ? goal.yaw_rad : 0.0);
    target.R_d = so3::desiredAttitude(Vec3::UnitZ(), psi);
    target.thrust_N = mass_kg_ * kGravity;
    a_cmd_.setZero();
    return target;
  }

  double dt = have_prev_ ? x.t_s - t_prev_ : 0.0;
  // The shaped reference moves on even over a long step (a slow loop, a gap), by at most
  // max_dt_s: frozen, it would hold the vehicle where it was seeded.
  const double shaper_dt = dt > 0.0 ? std::min(dt, s_.max_dt_s) : 0.0;
  if (!(dt > 0.0 && dt <= s_.max_dt_s)) dt = 0.0;
  t_prev_ = x.t_s;
  have_prev_ = true;

  const bool was_returning = returning_;  // the integral freezes like the other limits, a step late
  const FlatReference ref = trackedReference(x, goal, shaper_dt);
  const Vec3 e_p = x.p_W - ref.p_W;
  const Vec3 e_v = x.v_W - ref.v_W;
  // Anti-windup: an axis whose command was limited last step does not integrate (xy by the
  // tilt/norm limit or the far-error clip, z by the vertical limits or its error clip), nor
  // one whose error is outside the band, and the integral is clamped so its share of the
  // command never exceeds max_integral_accel. The far-error clip counts: flying back from
  // metres off in y, the x error may sit inside the band for seconds, and an x integral charged
  // meanwhile (measured: 1.4 m/s^2 after a 2.6 m excursion) throws the vehicle 2 m past the
  // reference once it is back. Nor while the attitude loop flies a path of its own (a recovery):
  // the error then is not this loop's to integrate. Nor horizontally on the shaped way back.
  for (int k = 0; k < 3; ++k) {
    const bool limited = k < 2 ? sat_horizontal_ || far_horizontal_ || was_returning
                               : sat_vertical_ || far_vertical_;
    const bool frozen =
        limited || !inner_followed_ || !(std::abs(e_p(k)) <= s_.integral_band_m);
    if (!frozen) integral_(k) += e_p(k) * dt;
    integral_(k) = std::clamp(integral_(k), -integral_limit_(k), integral_limit_(k));
  }
  // Far from the reference: fly back at a bounded speed and a bounded tilt (see the settings).
  Vec3 e_p_fb = e_p;
  const double e_xy = e_p.head<2>().norm();
  far_horizontal_ = e_xy > s_.max_position_error_m;
  if (far_horizontal_) e_p_fb.head<2>() *= s_.max_position_error_m / e_xy;
  e_p_fb.z() = std::clamp(e_p.z(), -s_.max_position_error_m, s_.max_position_error_m);
  far_vertical_ = e_p_fb.z() != e_p.z();
  // The bound is on the proportional-derivative part only: the integral (itself clamped) stays
  // free to hold off a steady disturbance, such as wind, larger than the bound.
  const Vec3 a_int = -K_.col(0).cwiseProduct(integral_);
  Vec3 a_pd = -(K_.col(1).cwiseProduct(e_p_fb) + K_.col(2).cwiseProduct(e_v));
  // The clipped law is velocity tracking of v_back toward the reference; beyond the clip
  // radius track a faster speed that can still be braked at the feedback tilt (a margin for
  // the velocity loop's lag) so as to reach the clip radius at v_back.
  const double v_back = v_back_;
  // Far out, a faster way back (far_return): the tilt bound and the cruise speed blended by the
  // distance from the reference itself (not from the shaped one, which stays near the vehicle).
  const double far_d = (x.p_W.head<2>() - goal.p_W.head<2>()).norm();
  const double far_w = s_.far_return.weight(far_d);
  // (At or beyond 90 deg the feedback is unbounded, and the cruise below plans with what the
  // tilt limit gives.)
  const double tan_near = std::tan(std::min(s_.max_feedback_tilt_rad, s_.max_tilt_rad));
  const double tan_far_extra =
      std::max(0.0, std::tan(std::min(s_.far_return_tilt_rad, s_.max_tilt_rad)) - tan_near);
  const double tan_fb = tan_near + tan_far_extra * far_w;
  Eigen::Vector2d u_back = Eigen::Vector2d::Zero();  // toward the reference
  double speed_back = 0.0;                           // the cruise's target speed
  // return_speed_m_s at or below v_back is the plain clipped law, far out too.
  const bool cruise = far_horizontal_ && std::isfinite(v_back) && s_.return_speed_m_s > v_back;
  if (cruise) {
    // Half of what the feedback tilt gives: a margin for the cruise loop's lag. Far out the
    // tilt's blend is integrated over the way in, so the ramp can be braked all along it (the
    // tilt clamped at 45 deg, as the acceleration is).
    const double tan_near_r = std::min(tan_near, 1.0);
    const double extra_r = std::max(0.0, std::min(tan_near + tan_far_extra, 1.0) - tan_near_r);
    const double a_brake = 0.5 * kGravity * (tan_near_r + extra_r * far_w);
    const double a_brake_near = 0.5 * kGravity * tan_near_r;
    const double beyond = e_xy - s_.max_position_error_m;
    const double far_reach = 0.5 * kGravity * extra_r *
                             (s_.far_return.integral(e_xy) -
                              s_.far_return.integral(s_.max_position_error_m));
    const double ramp =
        std::sqrt(v_back * v_back + 2.0 * a_brake_near * beyond + 2.0 * far_reach);
    const double return_speed =
        s_.return_speed_m_s +
        std::max(0.0, s_.far_return_speed_m_s - s_.return_speed_m_s) * far_w;
    speed_back = std::min(return_speed, ramp);
    u_back = -e_p.head<2>() / e_xy;
    // On the ramp the target slows as the vehicle closes in: feed that forward, or the loop
    // trails it by a / gain and comes in too fast. Faded in over the first 0.5 m/s below the
    // cruise speed and, like the gain, blended into the clipped law (which has none) over the
    // first clip radius beyond it: the cruise law then meets the clipped law without a step.
    const double w = std::min(1.0, beyond / s_.max_position_error_m);
    const double closing = e_v.head<2>().dot(u_back);
    const double fade = w * std::clamp((return_speed - ramp) / 0.5, 0.0, 1.0);
    const Eigen::Vector2d a_ff = -fade * a_brake * closing / ramp * u_back;
    const double gain = K_(0, 2) + (std::min(s_.return_gain_per_s, K_(0, 2)) - K_(0, 2)) * w;
    a_pd.head<2>() = a_ff - gain * (e_v.head<2>() - speed_back * u_back);
  }
  double brake_vertical = 0.0;  // the braking floor on the vertical acceleration [m/s^2]
  if (s_.max_feedback_tilt_rad < 0.5 * M_PI) {
    const double a_xy = a_pd.head<2>().norm();
    const double vertical = std::max(0.0, ref.a_W.z() + a_int.z() + a_pd.z() + kGravity);
    // Braking a speed above the return speed may tilt more (see the setting). Cruising back,
    // only what is too fast toward the reference, away from it or sideways counts.
    const double speed_error = cruise ? unwantedSpeed(e_v.head<2>(), u_back, speed_back)
                                      : e_v.head<2>().norm();
    const double excess = std::isfinite(v_back) && v_back > 0.0
                              ? std::clamp((speed_error - v_back) / v_back, 0.0, 1.0)
                              : 0.0;
    // Above max_tilt the envelope would cut it anyway.
    const double tan_brake = std::max(
        tan_fb, std::tan(std::max(s_.max_feedback_tilt_rad,
                                  std::min(s_.max_braking_tilt_rad, s_.max_tilt_rad))));
    // The tilt needs a thrust to brake with: above the reference and climbing (after a fall
    // arrested at full thrust) the vertical loop asks for little, and the bound on it alone
    // left a vehicle thrown at 12 m/s coasting outward for a second (see the setting).
    brake_vertical = excess * s_.braking_thrust_floor * kGravity;
    const double a_xy_max =
        (tan_fb + (tan_brake - tan_fb) * excess) * std::max(vertical, brake_vertical);
    if (a_xy > a_xy_max) a_pd.head<2>() *= a_xy_max / a_xy;
  }
  // Rotor drag acts in the rotor plane: on the reference velocity's part perpendicular to b3.
  const Vec3 a_drag = rotorDragFeedForward(drag_per_mass_, ref.v_W, x.R_WB.col(2));
  Vec3 T_raw = mass_kg_ * (ref.a_W + a_drag + a_int + a_pd + kGravity * Vec3::UnitZ());
  bool raised = false;
  if (brake_vertical > 0.0) {
    // ... and the envelope keeps the vertical first, so the vertical is raised (up to that
    // floor) to what the horizontal needs within the tilt limit.
    const double need = std::hypot(T_raw.x(), T_raw.y()) / std::tan(s_.max_tilt_rad);
    const double z = std::max(T_raw.z(), std::min(need, mass_kg_ * brake_vertical));
    raised = z > T_raw.z();
    T_raw.z() = z;
  }
  const Vec3 T_d = envelope_.saturate(T_raw, &sat_vertical_, &sat_horizontal_);
  // A raised vertical is a limit for the z integral like the envelope's (anti-windup).
  sat_vertical_ = sat_vertical_ || raised;
  a_cmd_ = T_d / mass_kg_ - kGravity * Vec3::UnitZ();

  // Free heading: track whatever heading the vehicle has now (no yaw error), with no yaw-rate
  // feed-forward, so only roll and pitch are asked for.
  const double psi_d = headingFree() ? so3::heading(x.R_WB) : ref.yaw_rad;
  const double psi_dot = headingFree() ? 0.0 : ref.yaw_rate_rad_s;
  const FlatAttitude fa = flatAttitude(T_d, mass_kg_ * ref.j_W, psi_d, psi_dot);
  target.R_d = fa.R_d;
  // The feed-forward rate is bounded by what the gyro (and the attitude loop) accepts.
  target.omega_d = fa.omega_d.cwiseMax(-omega_max_).cwiseMin(omega_max_);
  target.thrust_N = T_d.norm();
  return target;
}

void PositionLqrController::notifyRotorFailure(int rotor) {
  if (rotor < 0 || rotor >= rotors_) return;
  failed_rotor_ = rotor;
  // The failed rotor and its opposite stop (the attitude loop zeroes the pair to keep the
  // moment balance), so only the others carry the weight.
  const int usable = rotors_ - (opposite_[static_cast<std::size_t>(rotor)] != rotor ? 2 : 1);
  envelope_.max_thrust_N = usable * f_max_N_ * (1.0 - s_.thrust_margin);
}

void PositionLqrController::reset() {
  integral_.setZero();
  a_cmd_.setZero();
  have_prev_ = false;
  sat_vertical_ = sat_horizontal_ = false;
  far_vertical_ = far_horizontal_ = false;
  inner_followed_ = true;
  followed_before_ = true;
  failed_rotor_ = -1;
  returning_ = false;
  envelope_.max_thrust_N = rotors_ * f_max_N_ * (1.0 - s_.thrust_margin);
}

}  // namespace so3nmpc
