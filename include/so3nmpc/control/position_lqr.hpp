#pragma once
// The paper's outer loop (Kamel et al. 2015, eqs. 4-6): per axis a double integrator
// p_ddot = a_cmd with an integral state, x = [int e_p dt, e_p, e_v], e_p = p - p_ref,
// e_v = v - v_ref, controlled by an LQR gain, plus the reference acceleration as feed-forward:
//   a_cmd = a_ref - K x,     T_d = m (a_cmd + g e3)   (limited in tilt and magnitude),
//   R_d = so3::desiredAttitude(T_d, psi_d),  omega_d by differential flatness from the jerk.
// After a rotor failure the heading is freed (psi_d := current heading) and the thrust limit
// drops to the rotors that remain; the position is still held.
#include <array>
#include <string>

#include "so3nmpc/control/cascade.hpp"
#include "so3nmpc/control/return_shaper.hpp"
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc {

/// LQR weights of one axis: cost int (q_int xi^2 + q_pos e_p^2 + q_vel e_v^2 + r u^2) dt,
/// u = a_cmd - a_ref [m/s^2], xi = int e_p dt [m s].
struct AxisLqrWeights {
  double q_int = 1.0;  ///< [1/(m^2 s^2)] integral of the position error
  double q_pos = 1.0;  ///< [1/m^2]
  double q_vel = 1.0;  ///< [s^2/m^2]
  double r = 1.0;      ///< [s^4/m^2] acceleration effort
};

/// Defaults: see configs/controllers/position_lqr.yaml for the reasons.
struct PositionLqrSettings {
  /// K = [2, 8.32, 5.06]: poles -0.29 and -2.39 +- 1.12i rad/s.
  AxisLqrWeights xy{4.0, 49.0, 9.0, 1.0};
  /// K = [3, 11.91, 6.99]: real poles -0.30, -2.21, -4.48 rad/s (no altitude overshoot).
  AxisLqrWeights z{9.0, 100.0, 25.0, 1.0};
  double max_tilt_rad = 0.7853981633974483;  ///< 45 deg between T_d and e3
  /// Fraction of the usable rotors' total thrust n f_max kept for attitude control. Small,
  /// because a recovery needs the thrust to stop a fall and the NMPC trades collective for
  /// moments itself (Q_T against Q_R); flip_recovery loses 2.74 m at 0.05, 3.1 m at 0.2.
  double thrust_margin = 0.05;
  /// Lower bound on the vertical thrust, as a fraction of the weight m g.
  double min_thrust_fraction = 0.25;
  /// |K_int * integral| per axis is clamped to this [m/s^2].
  double max_integral_accel_m_s2 = 2.0;
  /// An axis integrates only while |e_p| is within this band [m]: the integral is there for
  /// steady offsets (mass error, wind), and integrating a large transient error only adds
  /// overshoot after it. Infinity integrates always.
  double integral_band_m = 0.5;
  /// A time step longer than this (a gap, a restart) is not integrated [s].
  double max_dt_s = 0.05;
  /// The position error the LQR sees is clipped to this (horizontal: its norm, vertical: its
  /// size) [m]. Far from the reference the loop then flies back at a bounded speed,
  /// K_pos / K_vel times this (1.6 m/s horizontally, 1.7 m/s vertically with the default gains),
  /// instead of accelerating on a large error that it cannot brake in time (the thrust can brake
  /// a climb only at (1 - min_thrust_fraction) g). Infinity: the linear law everywhere.
  double max_position_error_m = 1.0;
  /// Bound on the tilt the horizontal proportional-derivative feedback may add [rad]:
  /// |a_pd,xy| <= tan(this) (a_z + g), a_z the vertical acceleration commanded. The integral's
  /// share (clamped by max_integral_accel) and the reference's own acceleration come on top,
  /// unbounded by it. It keeps a recovery level: a vehicle knocked far off flies back at a
  /// few degrees of tilt instead of at the tilt limit. pi/2 or more: only max_tilt limits it.
  /// 12 deg: the shaped way back accelerates at 3/4 of it (1.56 m/s^2, 9 deg of tilt, so a
  /// recovery stays under the 10 deg that counts as level); at 8 deg sweep cases thrown 13-16 m
  /// were still flying home when the 10 s window closed (103-case sweep: 89 -> 95 home).
  double max_feedback_tilt_rad = 12.0 * M_PI / 180.0;
  /// ... raised towards this [rad] while the horizontal speed error exceeds the return speed
  /// v_back = K_pos / K_vel x max_position_error_m (fully at 2 v_back): a vehicle thrown at
  /// 10 m/s (a spinning sweep case) brakes instead of sliding 30 m at the feedback tilt, while
  /// the return flight itself stays level. In (0, pi/2), used up to max_tilt_rad; at or below
  /// max_feedback_tilt_rad: off. 45 deg (the tilt limit; the thrust envelope keeps the vertical
  /// first, so the braking gets what the sink leaves): at 30 deg case 937 of the 1003-case
  /// sweep (16.8 rad/s of yaw) slid 20.3 m and was still 1.3 m out when the 10 s window closed;
  /// at 45 deg it slides 18.4 m and is home (sweep 893 -> 894, noisy 886 -> 887, none lost; the
  /// farthest thrown cases 1.5-1.7 m less far, 0.07 m more altitude lost at most).
  double max_braking_tilt_rad = 45.0 * M_PI / 180.0;
  /// Horizontal cruise speed of the flight back from beyond max_position_error_m [m/s]. Far out,
  /// the loop tracks a speed toward the reference that rises from v_back at the clip radius as
  /// sqrt(v_back^2 + 2 a d) (a: half of what max_feedback_tilt_rad gives; d: the distance beyond
  /// the clip radius) up to this, so it comes in to the clip radius at v_back and the linear law
  /// takes over; the braking tilt is for a speed above that target (or away from, or across,
  /// the way back), not for the target itself. At or below v_back: the plain clipped law
  /// (1.6 m/s). Measured (103-case sweep): 5 more cases home within the 10 s window. With the
  /// shaped way back on (return_jerk_m_s3 > 0) this is its cruise speed instead.
  double return_speed_m_s = 4.0;
  /// Velocity gain of that cruise [1/s] (the LQR's own, 6.3/s, if lower). Low, so the tilt
  /// turns from speeding up to braking at under 0.5 rad/s: at the LQR's gain the flip's return
  /// flight turned at 0.84 rad/s and no longer counted as recovered.
  double return_gain_per_s = 3.0;
  /// Jerk bound of the shaped way back [m/s^3] (control/return_shaper.hpp): once the vehicle is
  /// beyond max_position_error_m horizontally, or the attitude loop hands control back after a
  /// recovery of its own with the vehicle off the reference (0.1 m or 0.3 m/s), and the
  /// attitude loop follows this loop's target, the loop tracks a reference of its own, seeded
  /// at the vehicle (position, velocity, the acceleration its thrust gives) and re-seeded when
  /// the vehicle is off it (half the clip radius, or v_back), that flies home at
  /// return_speed_m_s with 3/4 of max_feedback_tilt_rad's acceleration (raised toward
  /// max_braking_tilt_rad's for a speed the way back does not want, from v_back over it, fully at
  /// 2 v_back) and velocity gain return_gain_per_s; its acceleration and jerk are fed forward.
  /// Cruising, the tilt then turns at about this / g (braking hard, faster). While the attitude
  /// loop flies a recovery of its own the clipped law (with its braking) applies. 0: off (the
  /// cruise law above flies back). Measured (flip_recovery, coast on): level 1.08 s after the
  /// flip (1.14 s with the cruise law, and only by timing), at most 2.2 m off (2.8 m); with
  /// noise and 5 ms delay 1.23 s (3.84 s); the 103-case sweep unchanged (77 home).
  double return_jerk_m_s3 = 3.0;
  /// Feed the rotor drag of the reference velocity forward: a_ff += (c / m) v_ref,perp, with
  /// c = sum over rotors of rotor_drag_coefficient * w_hover (the vehicle's blade-flapping
  /// drag, linear in the airspeed perpendicular to b3). Without it the drag of a 1.9 m/s spiral
  /// (0.37 m/s^2 on the Firefly) is left to the slow integral and the vehicle trails the
  /// reference by 4 cm. No effect for a vehicle without rotor drag.
  bool rotor_drag_feedforward = true;
  /// The faster way back from far out: beyond far_return.start_m of horizontal distance from
  /// the reference the feedback tilt bound, the cruise speed (of the cruise law and of the shaped
  /// way back) and the shaped way back's acceleration (3/4 of the tilt's) are blended toward
  /// far_return_tilt_rad and far_return_speed_m_s, fully at far_return.full_m. The flip's way
  /// back (2-3.5 m) stays as above, so it still counts as level on its way home. Off: infinite
  /// start_m. Measured: configs/controllers/position_lqr.yaml.
  FarBlend far_return{5.0, 10.0};
  double far_return_tilt_rad = 30.0 * M_PI / 180.0;
  double far_return_speed_m_s = 10.0;
  /// While braking a horizontal speed above the return speed (the share `excess` of the braking
  /// tilt in use, 0-1), the tilt bound is taken on a vertical acceleration of at least
  /// excess x this x g, and the vertical thrust raised up to that to carry the horizontal within
  /// max_tilt_rad. 0: off (the bound on what the vertical loop asks for alone).
  double braking_thrust_floor = 0.6;
};

/// Empty if `s` is usable, else a message naming the field and value.
std::string validate(const PositionLqrSettings& s);

/// What the thrust vector may be: vertical part in [min, max], tilt from e3 at most max_tilt,
/// norm at most max. Saturation keeps the vertical part first (altitude before position).
struct ThrustEnvelope {
  double mass_kg = 1.0;
  double min_thrust_N = 0.0;  ///< lower bound on the vertical component
  double max_thrust_N = 0.0;  ///< bound on |T|
  double max_tilt_rad = 0.0;

  /// The nearest admissible thrust vector in the order above; flags say what was limited.
  Vec3 saturate(const Vec3& T_N, bool* vertical_limited, bool* horizontal_limited) const;
  /// Empty if T = m (a + g e3) is admissible; otherwise which limit it breaks, with values.
  std::string violation(const Vec3& a_W) const;
};

/// The envelope the controller uses for `usable_rotors` rotors (n, or fewer after a failure).
ThrustEnvelope thrustEnvelope(const Vehicle& vehicle, const PositionLqrSettings& s,
                              int usable_rotors);

/// Per-axis gains [K_int, K_pos, K_vel] from the continuous-time LQR of the axis.
/// Throws std::invalid_argument (via solveContinuousLqr) for unusable weights.
Eigen::RowVector3d axisLqrGain(const AxisLqrWeights& w);

class PositionLqrController final : public PositionController {
 public:
  /// Throws std::invalid_argument naming the field for unusable settings.
  PositionLqrController(const Vehicle& vehicle, const PositionLqrSettings& settings = {});

  std::string name() const override { return "position_lqr"; }
  /// One control step; allocation-free. A non-finite state or reference gives a level,
  /// hover-thrust target and leaves the integrators untouched.
  AttitudeTarget update(const StateEstimate& x, const FlatReference& ref) override;
  /// Frees the heading and lowers the thrust limit to the rotors that remain.
  void notifyRotorFailure(int rotor) override;
  /// No axis integrates while the attitude loop does not fly this loop's target.
  void innerLoopFollowed(bool followed) override { inner_followed_ = followed; }
  /// Integrators to zero, failure cleared.
  void reset() override;

  /// Rows x, y, z; columns [K_int, K_pos, K_vel].
  const Mat3& gains() const { return K_; }
  const PositionLqrSettings& settings() const { return s_; }
  const ThrustEnvelope& envelope() const { return envelope_; }
  /// The integral states [m s].
  const Vec3& integral() const { return integral_; }
  /// The last commanded acceleration (after limits) [m/s^2].
  const Vec3& lastAcceleration() const { return a_cmd_; }
  /// Whether the last step hit the thrust/tilt limits (vertical, horizontal).
  bool verticalSaturated() const { return sat_vertical_; }
  bool horizontalSaturated() const { return sat_horizontal_; }
  bool headingFree() const { return failed_rotor_ >= 0; }
  /// Whether the last step tracked the shaped way back (see return_jerk_m_s3).
  bool returning() const { return returning_; }

 private:
  /// The reference the LQR tracks this step: `ref`, or its horizontal part replaced by the
  /// shaped way back.
  FlatReference trackedReference(const StateEstimate& x, const FlatReference& ref, double dt);

  PositionLqrSettings s_;
  double mass_kg_;
  Vec3 omega_max_;
  int rotors_;
  std::array<int, kMaxRotors> opposite_{};
  double f_max_N_;
  double drag_per_mass_ = 0.0;  ///< c / m of rotor_drag_feedforward [1/s]
  Mat3 K_;
  Vec3 integral_limit_;
  ThrustEnvelope envelope_;

  Vec3 integral_ = Vec3::Zero();
  Vec3 a_cmd_ = Vec3::Zero();
  double t_prev_ = 0.0;
  bool have_prev_ = false;
  bool sat_vertical_ = false, sat_horizontal_ = false;
  /// The position error was clipped to max_position_error_m last step (per direction).
  bool far_vertical_ = false, far_horizontal_ = false;
  bool inner_followed_ = true;
  bool followed_before_ = true;  ///< inner_followed_ at the previous step
  int failed_rotor_ = -1;
  /// The clipped law's return speed K_pos / K_vel x max_position_error_m [m/s] (horizontal).
  double v_back_ = 0.0;
  bool shaping_ = false;  ///< return_jerk_m_s3 > 0
  ReturnShaper shaper_;
  bool returning_ = false;
};

}  // namespace so3nmpc
