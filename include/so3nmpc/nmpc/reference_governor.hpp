#pragma once
// A reference governor on SO(3): when the attitude error is larger than the NMPC's 50 ms horizon
// can handle, the OCP is not given R_d but an intermediate attitude reference along a rotation
// path the vehicle can fly, with the path's rate as feed-forward.
//
// Why. The paper's cost taken literally cannot recover from large errors: with R_d = I,
// |e_R|^2 = sin^2(angle) has zero slope at 90 deg and a false minimum at 180 deg, the terminal
// cone's b3^T e3 has zero gradient upside down, and from rest the vehicle turns only a few degrees
// in 50 ms, so no node of the horizon can get near R_d. The governor keeps every node's error
// small and the Gauss-Newton model informative; below the release angle it hands R_d back, and
// the paper's cost runs unchanged.
//
// The path (recomputed every step from the predicted attitude R and rate omega, so it never runs
// away from the vehicle), in the body frame of R with E = R^T R_d:
//   E = exp(theta_t a^) exp(psi e3^),   a perpendicular to e3 (tilt first, then heading),
//   R_ref,k = R exp(s_k a^) exp(y_k e3^),
// where s_k in [0, theta_t] and y_k in [0, psi] follow bang-bang rate profiles bounded by a
// fraction of the angular acceleration the rotors can give about a (roll/pitch) and about b3
// (yaw), starting from the current rate. The tilt goes first because it is fast (small inertia,
// long lever arms) and because thrust pointing down is what brings the vehicle down; the slow
// yaw starts once the tilt is nearly done and runs at its own rate. The path's angular acceleration
// is returned too: the controller turns it into the thrusts U_ss the input cost is measured from,
// so the cost does not fight the moments the path needs (the heading moments in particular cost a
// lot of thrust). Upside down (theta_t near pi) the tilt axis is ill-defined: every horizontal axis
// flips b3. The governor then takes the horizontal axis of the full geodesic when the heading is
// tracked (E is then a half-turn about it, so no heading is lost), or the body axis with the
// smallest inertia perpendicular to b3 when the heading is free (roll for the Firefly), and keeps
// that choice (sticky, in the world frame) until the error has left the ambiguous region, so noise
// cannot make it chatter between directions.
#include <array>

#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc::nmpc {

struct GovernorSettings {
  bool enabled = true;
  /// The governor takes over when the geodesic error angle(R^T R_d) (the tilt error, if the
  /// heading is free) exceeds this [rad] ...
  double engage_angle_rad = 30.0 * M_PI / 180.0;
  /// ... and hands R_d back once it is below this [rad] (hysteresis).
  double release_angle_rad = 10.0 * M_PI / 180.0;
  /// Share of the available angular acceleration the tilt profile plans with; the rest is the
  /// NMPC's margin for feedback, motor lag and the other axes.
  double tilt_acceleration_fraction = 0.8;
  /// Share it plans to brake with: smaller, because braking comes after the fast part, when
  /// gyroscopic moments and the rotor lag (tau_down) eat into the margin.
  double tilt_deceleration_fraction = 0.4;
  /// The same two shares for the heading profile.
  double yaw_acceleration_fraction = 0.6;
  double yaw_deceleration_fraction = 0.4;
  /// The heading profile starts only once the tilt left to do is below this [rad]: until then
  /// every rotor's margin goes to the tilt (tilt priority).
  double heading_after_tilt_rad = 10.0 * M_PI / 180.0;
  /// Profile rate cap as a share of the OCP's omega_max (stays clear of the soft rate limit).
  double rate_fraction = 0.7;
  /// Tilt errors within this of pi use the sticky axis [rad].
  double sticky_band_rad = 15.0 * M_PI / 180.0;
  /// Collective asked for while the thrust points away from b3_d, as a share of the mid-range
  /// collective sum (f_min + f_max)/2, where differential thrust is largest (the header comment
  /// explains the rule).
  double turning_thrust_fraction = 1.0;
  /// The relaxed terminal cone stays this far (in b3^T e3) below the planned terminal attitude.
  double cone_margin = 0.1;
};

/// Empty if `s` is usable, otherwise a message naming the bad field and its value.
std::string validate(const GovernorSettings& s);

/// References for nodes 0..N.
struct GovernedReference {
  static constexpr int kMaxNodes = 401;
  int nodes = 0;
  std::array<Mat3, kMaxNodes> R_ref;
  std::array<Vec3, kMaxNodes> omega_ref;  ///< in the reference frame
  /// Angular acceleration of the path over interval k (k < N; 0 at N), for the feed-forward.
  std::array<Vec3, kMaxNodes> alpha_ref;
  /// Collective thrust to ask for at node k [N] (see the top of this header).
  std::array<double, kMaxNodes> thrust;
  double theta_tilt = 0.0;  ///< planned tilt [rad]
  double psi = 0.0;         ///< planned heading change [rad]
};

/// Angular acceleration [rad/s^2] the rotors can surely give about body axis `a` (unit) at
/// collective thrust `thrust_N`: the largest lambda for which the least-norm allocation of the
/// wrench [T; lambda J a] stays inside [f_min, f_max] (rotors with f_max <= f_min are left out).
/// A feasible point, so an underestimate of the true (linear-programme) maximum; 0 when even the
/// thrust alone does not fit. Gyroscopic terms are ignored (the path starts from the current rate).
double availableAngularAcceleration(const Vehicle& v, const RotorVec& f_min, const RotorVec& f_max,
                                    double thrust_N, const Vec3& a);

class ReferenceGovernor {
 public:
  /// Throws std::invalid_argument naming the bad field of `s`, or for N or dt out of range.
  ReferenceGovernor(const Vehicle& vehicle, const GovernorSettings& s, const Vec3& omega_max_rad_s,
                    double dt_s, int N);
  ReferenceGovernor(const Vehicle&& vehicle, const GovernorSettings& s, const Vec3& omega_max,
                    double dt_s, int N) = delete;

  /// Plans from the anchor (R, omega) for `target` and rotor bounds [f_min, f_max]. Returns
  /// false (and leaves `out` alone) when the governor is disengaged: use R_d. Allocation-free.
  bool plan(const Mat3& R, const Vec3& omega_B, const AttitudeTarget& target, const RotorVec& f_min,
            const RotorVec& f_max, GovernedReference* out);

  bool engaged() const { return engaged_; }
  /// Forgets the engagement and the sticky axis.
  void reset();
  const GovernorSettings& settings() const { return settings_; }

 private:
  /// s_k, v_k of a bang-bang profile to `goal` from rate v0.
  void profile(double goal, double v0, double accel, double decel, double v_cap,
               std::array<double, GovernedReference::kMaxNodes>* s,
               std::array<double, GovernedReference::kMaxNodes>* v) const;

  const Vehicle* vehicle_;
  GovernorSettings settings_;
  Vec3 omega_max_;
  double dt_;
  int N_;
  int roll_axis_;  ///< body axis (0 or 1) with the smallest inertia perpendicular to b3
  bool engaged_ = false;
  bool have_sticky_ = false;
  Vec3 sticky_axis_W_ = Vec3::Zero();
  std::array<double, GovernedReference::kMaxNodes> s_t_{}, v_t_{}, s_y_{}, v_y_{};
};

}  // namespace so3nmpc::nmpc
