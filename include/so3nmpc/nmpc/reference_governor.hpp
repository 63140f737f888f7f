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
//   R_ref,k = R exp(s_k a^ + c_k c^) exp(y_k e3^),   c perpendicular to a and e3,
// (c_k = 0 unless the vehicle turns toward b3_d faster than it can brake: see
// overshoot_cross_braking_fraction), where s_k in [0, theta_t] and y_k in [0, psi] follow
// bang-bang rate profiles bounded by a fraction of the angular acceleration the rotors can give
// about a (roll/pitch) and about b3 (yaw), starting from the current rate. The tilt goes first
// because it is fast (small inertia, long lever arms) and because thrust pointing down is what
// brings the vehicle down; the slow yaw starts once the tilt is nearly done and runs at its own
// rate. The path's angular acceleration is returned too: the controller turns it into the thrusts
// U_ss the input cost is measured from, so the cost does not fight the moments the path needs
// (the heading moments in particular cost a lot of thrust). Upside down (theta_t near pi) the
// tilt axis is ill-defined: every horizontal axis flips b3. The governor then takes the
// horizontal axis of the full geodesic when the heading is tracked (E is then a half-turn about
// it, so no heading is lost), or the body axis with the smallest inertia perpendicular to b3 when
// the heading is free (roll for the Firefly), and keeps that choice (sticky, in the world frame)
// until the error has left the ambiguous region, so noise cannot make it chatter between
// directions.
// The collective (altitude_saving_collective, the default): while a node's planned thrust axis
// points away from b3_d (more than 90 deg) it asks for none, so the prioritised feed-forward
// allocation gives just what the planned moment needs (the long-lever rotors: thrust pointing
// down pushes the vehicle down); beyond the release angle but pointing up it asks for |T_d|,
// which the allocation reduces to what the braking moment leaves; within the release angle for
// |T_d| b3_ref . b3_d. That is the shape of the minimum-altitude-loss flip (tools/flip_floor.py).
// The older mid-range schedule asks for min(|T_d|, c T_mid) beyond the release angle, with
// T_mid = sum (f_min + f_max)/2 (where the differential thrust is largest) and
// c = turning_thrust_fraction: the time-optimal flip, bang-bang moments at mid collective; it
// loses 0.7 m more altitude in flip_recovery.
#include <array>

#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc::nmpc {

/// The schedule of a half-turn from (near) rest: flip_recovery and the sweep's exact half-turns.
/// Its optimum is known (tools/flip_floor.py, Firefly with rotor lag): ~80 ms with the largest
/// moment, then the one longest-lever rotor alone at f_max (the others off: thrust pointing down
/// pushes the vehicle down), switching near 100 deg of tilt (before the thrust points up, so the
/// rotors have spun up by then) to all the others at f_max (the same moment, braking, at the
/// largest collective), then through level at full thrust. The shares below reproduce it: on the
/// Firefly 0.5 of the largest roll moment is exactly one long-lever rotor (about pitch, whose
/// levers differ, the same shares are a close pattern of two), and a heavy U - U_ss weight makes
/// the NMPC fly the pattern rather than trade it for attitude error. For large initial rates (the
/// sweep) the same values lose more than they save, hence a schedule of its own, chosen once per
/// engagement (and only with every rotor working). It ends when the coast through level is
/// over, or, if no coast has started by then, once the tilt left is below the release angle (a
/// coast that starts after that flies with the ordinary input weight).
struct HalfTurnSchedule {
  bool enabled = true;
  /// Chosen when the engagement starts with the tilt within tilt_band_rad of upside down ...
  double tilt_band_rad = 15.0 * M_PI / 180.0;
  /// ... and |omega| at most this [rad/s] ...
  double max_rate_rad_s = 2.0;
  /// ... and the tilt axis within this of the roll or pitch axis [rad]: the optimum above is
  /// that of a turn about a principal axis (about the diagonal the heavy input weight costs
  /// more heading control than the pattern saves: attitude-only 180 deg about (1, 1, 0) settles
  /// in 1.24 s instead of 0.95 s).
  double axis_band_rad = 15.0 * M_PI / 180.0;
  /// Plan shares of the largest moment about the tilt axis (see the saving_* fields below); the
  /// boost share may exceed 1 (the NMPC then gives what the rotors have, f_max on one side).
  double acceleration_fraction = 0.52;
  double deceleration_fraction = 0.4;
  double boost_fraction = 1.5;
  double boost_band_rad = 7.0 * M_PI / 180.0;
  /// As braking_lead_s below.
  double braking_lead_s = 0.01;
  /// A node whose thrust axis reaches 90 deg from b3_d within this time [s] at its planned tilt
  /// rate already asks for |T_d| (rotor spin-up, 12.5 ms on the Firefly, plus a step).
  double collective_lead_s = 0.02;
  /// R_U multiplier on the plan's nodes (as input_weight_factor below).
  double input_weight_factor = 10.0;
};

/// Recovery from a fast spin about b3 (the sweep's large initial yaw rates). A path that tilts b3
/// about a horizontal axis at a planned rate v while the body spins at r about b3 needs a moment
/// of about J_zz |r| v across that axis just to stay straight (the gyroscopic coupling; exactly
/// that for J_xx = J_yy, within 11 % on the Firefly): 2.6 N m for 6 rad/s of tilt at 4.4 rad/s of
/// spin, about all its rotors give (2.3 N m about pitch, 2.6 N m about roll). Tracking such a
/// path, the NMPC spends its moments holding the path and brakes the transverse rate that the
/// nutation would have carried up, then tilts from rest against the gyroscopic stiffness. While
/// |omega_z| exceeds min_rate_rad_s and the tilt left exceeds exit_angle_rad (entered 5 deg
/// above it, left below 0.8 min_rate_rad_s or below the angle; every rotor working), every node
/// therefore gets one target instead of the path: the attitude turned along the plan's tilt by
/// at most step_rad (toward b3_d, about the sticky axis near upside down; the error stays below
/// 90 deg, where e_R still pulls the right way), heading and yaw rate free, and as its rate the
/// spin about the target's b3 (r b3_target), which seen from the body asks for a transverse
/// rate r sin(step) about a x e3, at right angles to the tilt axis a: the angular momentum leans
/// toward the target and b3 follows it. U_ss has no moment, so the OCP, whose model has the
/// gyroscopic terms, chooses the moments over its horizon. The collective is what the path's
/// moments would take of the plan's request (asking for none upside down would leave no moment
/// either: f >= f_min). Below the exit the path takes over again and brakes the spin. Measured
/// (100-case sweep, seeds 1 / 2 / 3): 89 / 86 / 89 of 103 home instead of 77 / 72 / 74;
/// docs/formulation.md, section 5.
struct SpinTarget {
  bool enabled = true;
  double min_rate_rad_s = 3.0;
  double exit_angle_rad = 20.0 * M_PI / 180.0;
  double step_rad = 75.0 * M_PI / 180.0;
};

/// Full collective while sinking near level in a yaw spin. Once the tilt is nearly done but the
/// vehicle still falls (the position loop asks for at least coast_thrust_fraction of the rotors'
/// sum) and spins about b3, the plan's bang-bang levelling moments, which the prioritised
/// feed-forward pays for with collective, are what the sink costs: sweep case 440 (133 deg,
/// 15.5 rad/s) is level at 1.25 s falling at 5.4 m/s and flies the next 0.4 s at 19-30 N of the
/// 36.8 N while the tilt swings 6-23 deg about level. So while b3 is within max_tilt_rad of world
/// up (cos of it is the share of the thrust that works against the sink), |omega_z| is at least
/// min_spin_rad_s and the roll/pitch rate at most max_cross_rate_rad_s (faster, holding full
/// thrust lets the turn run on past level: case 449 swung out to 37 deg), and no spin target
/// applies (under one, see spin_target_max_tilt_rad below; and every rotor works), every node's
/// U_ss is every rotor at f_max, the collective asked is their sum and the input weight the
/// ordinary one: the NMPC takes rotors off full thrust only as far as its attitude error is
/// worth it. Without both gates (spin and cross
/// rate) the plan's own braking is better on the low-yaw cases (flip_recovery 1.79 -> 1.91 m,
/// 100-case sweep case 99 2.85 -> 4.19 m); the spin gate alone is not needed (min_spin_rad_s 0:
/// 1.787 m, 2.84 m, and the same 898 of 1003 with 1.7 m less lost in all; it stays at the value
/// the noisy and seed-2 sweeps were measured with). Measured on the 1003-case sweep: 894 -> 898 home (210, 350, 440, 976), none lost,
/// 332 cases lose less altitude (29.8 m in all), 2 more (by 0.02 m); noisy 887 -> 891; held-out
/// seed 2 897 -> 903, none lost; flip_recovery, spiral and the squares unchanged. max_tilt_rad
/// 0: off.
/// Under the spin target too, with b3 within spin_target_max_tilt_rad of up (and the other
/// gates above): the spin target's collective is the path's without its moments, which leaves
/// a vehicle that is nearly level, falling and still spinning short of full thrust. 0: off.
/// Measured: configs/controllers/nmpc.yaml.
struct SinkCollective {
  double max_tilt_rad = 30.0 * M_PI / 180.0;
  double min_spin_rad_s = 2.0;
  double max_cross_rate_rad_s = 3.0;
  double spin_target_max_tilt_rad = 45.0 * M_PI / 180.0;
  /// Under the spin target, also while the top of b3's nutation cone is within this of up,
  /// whatever the roll/pitch rate (0: off; spin_target_max_tilt_rad 0 then leaves this gate on):
  /// the angle of the angular momentum from up plus the cone's half-angle
  /// atan(|J_xy w_xy| / |J_z w_z|), the largest tilt b3 reaches going round h free of torque on
  /// an axisymmetric body. A fast cross rate then swings b3, not h. On the Firefly (J_x, J_y 24 %
  /// apart) the half-angle itself varies round the cone, so b3 may swing a little further: in
  /// torque-free simulation 0.5-1 deg for most rates, 7 deg at 10 rad/s across and 8 about b3;
  /// 55 deg is a measured gate, not a bound. Only up to cone_max_spin_rad_s of spin: a faster one holds
  /// so much angular momentum that the moments turn h up slowly, and full thrust for that long
  /// at 45-55 deg throws the vehicle 30-35 m sideways, too far to be home in the sweep's 10 s.
  /// Measured: configs/controllers/nmpc.yaml.
  double spin_target_max_cone_rad = 55.0 * M_PI / 180.0;
  double cone_max_spin_rad_s = 11.0;
  /// The same cone gate without the spin target (0: off), OR-ed with max_tilt_rad and its
  /// cross-rate gate: a vehicle past the spin target's exit (20 deg) still swings round h.
  double max_cone_rad = 55.0 * M_PI / 180.0;
};

struct GovernorSettings {
  bool enabled = true;
  /// The governor takes over when the geodesic error angle(R^T R_d) (the tilt error, if the
  /// heading is free) exceeds this [rad] ...
  double engage_angle_rad = 30.0 * M_PI / 180.0;
  /// ... and hands R_d back once it is below this [rad] (hysteresis) ...
  double release_angle_rad = 10.0 * M_PI / 180.0;
  /// ... and the rate error |omega - R^T R_d omega_d| is below this [rad/s].
  double release_rate_rad_s = 1.5;
  /// Share of the available angular acceleration (the yaw-neutral least-norm estimate, see
  /// availableAngularAcceleration) the tilt profile plans with. Above 1 is allowed (up to 2): the
  /// least-norm figure is not the largest the rotors can give (hexacopter roll at mid collective:
  /// one side at f_max gives 2 l f_max against the yaw-neutral 1.5 l f_max), and the controller's
  /// prioritised feed-forward gives up yaw moment first to approach it.
  double tilt_acceleration_fraction = 1.1;
  /// Share it plans to brake with: smaller, because braking comes after the fast part, when
  /// gyroscopic moments and the rotor lag (tau_down) eat into the margin. Measured on
  /// flip_recovery (Firefly, motor lag): 1.1 / 0.8 lose 2.69 m, 1.2 / 0.8 2.56 m, 1.0 / 0.8 2.83 m,
  /// 0.8 / 0.4 (the first defaults) 4.35 m; in the attitude-only sweep of 50 random attitudes
  /// (tests/integration/test_nmpc_recovery.cpp) 1.2 / 0.8 leaves 4 cases unsettled after 3 s or
  /// tilted more than 3 deg after first levelling, 1.1 / 0.8 none.
  double tilt_deceleration_fraction = 0.8;
  /// The profiles start braking as if this much later [s]: the rotors need their spin-down
  /// time constant (25 ms on the Firefly) plus a control step to turn an accelerating moment
  /// into a braking one, and the NMPC's model has no motor lag to plan for it.
  double braking_lead_s = 0.03;
  /// The same two shares for the heading profile.
  double yaw_acceleration_fraction = 0.6;
  double yaw_deceleration_fraction = 0.4;
  /// The heading profile starts only once the tilt left to do is below this [rad]: until then
  /// every rotor's margin goes to the tilt (tilt priority).
  double heading_after_tilt_rad = 10.0 * M_PI / 180.0;
  /// Profile rate cap as a share of the OCP's omega_max (stays clear of the soft rate limit;
  /// the time-optimal half-turn of the Firefly peaks at ~15 rad/s, 0.9 x 1000 deg/s = 15.7).
  double rate_fraction = 0.9;
  /// Tilt errors within this of pi use the sticky axis [rad].
  double sticky_band_rad = 15.0 * M_PI / 180.0;
  /// Collective asked for while the thrust points away from b3_d, as a share of the mid-range
  /// collective sum (f_min + f_max)/2, where differential thrust is largest (the header comment
  /// explains the rule).
  double turning_thrust_fraction = 1.0;
  /// The same while the thrust points more than 90 deg away from b3_d (it then pushes the
  /// vehicle the wrong way: less collective costs turn rate but saves altitude).
  double inverted_thrust_fraction = 1.0;
  /// The relaxed terminal cone stays this far (in b3^T e3) below the planned terminal attitude.
  double cone_margin = 0.1;
  /// When the rate toward b3_d is more than 0.8 of the largest tilt moment could brake before it
  /// (v^2 > 2 0.8 a_top theta, a_top = maxTiltAcceleration; a fixed test, not the profile's own
  /// shares and lead, which brake at less), the path keeps the rate across its tilt axis instead
  /// of zeroing it, braked linearly at this share of a_top (the axis across is not a, so that is
  /// a scale, not its exact authority), with the path's attitude turned by it (the exact integral;
  /// the rate is Jr(phi) dphi/dt of that attitude): b3 then passes beside b3_d instead of through
  /// it at full speed and out the other side. Measured (seed 3, case 92: 114 deg, 17.3 rad/s, 14.7
  /// of it toward b3_d; the floor optimum loses 0.04 m): 5.29 m lost from 30 m
  /// at 0 (off), 0.22 m at 0.5; 100-case sweeps, seeds 1 / 2 / 3: 95 / 91 / 92 of 103 (91 on
  /// seed 3 off); without the overshoot condition 79 and 78 (seeds 1, 3). 0: off.
  double overshoot_cross_braking_fraction = 0.5;
  /// Turning away from b3_d fast enough that stopping would carry b3 below the horizon, the path
  /// goes on round the long way, along the circle b3 is on (about the roll/pitch rate's own
  /// axis, keeping all of that rate; straight away from b3_d that is through upside down), when
  /// that keeps b3 below the horizon, where the thrust pushes the vehicle down, for less time
  /// than stopping and coming back (estimates: braking at saving_reversal_fraction and speeding
  /// up at saving_acceleration_fraction of maxTiltAcceleration; going on from the present rate,
  /// sped up at saving_acceleration_fraction to the rate cap as the path's profile is, braking at
  /// saving_deceleration_fraction toward the circle's closest approach to b3_d): a pilot
  /// finishes the loop. 1003-case sweep, case 886 (26 deg, 13.9 rad/s away about
  /// pitch): stopping took b3 to 166 deg and 6.74 m from a 30 m hover, going on 1.72 m; case 562
  /// (82 deg, 5.3 rad/s away and 10.5 across) 5.92 m coming back, 1.41 m on its circle. Only
  /// with every rotor working, the spin target off and |omega_z| below spin.min_rate_rad_s (a
  /// fast spin is the spin target's: without this gate the 100-case sweep falls from 95 to 74 of
  /// 103), and not for a fast turn mostly across the tilt axis near its circle's lowest point
  /// (kRoundBottomAhead, kRoundBottomMinRate: it comes back up by itself). Chosen once and kept
  /// (as the sticky axis) until the angle left to the closest approach is back below
  /// pi - sticky_band_rad; given up if the turn about that axis stops or reverses, a rotor is
  /// lost, or the spin about b3 reaches spin.min_rate_rad_s (after which it is armed again only
  /// below 0.8 of that, until released).
  /// Arming ends a half-turn schedule (its collective lead would read the turn toward upside down
  /// as turning up). docs/experiments.md has the sweeps.
  bool long_way = true;
  /// The collective schedule of a tilt plan. false (mid-range): the rule at the top of this
  /// header, bang-bang moments at tilt_{ac,de}celeration_fraction of the least-norm authority.
  /// true (altitude-saving): while a node's thrust points away from b3_d it asks for the least
  /// collective its planned moment needs, while it points toward b3_d for |T_d| (the allocator
  /// keeps the moment first, so that is the most collective the moment leaves), and the profile
  /// plans with saving_{ac,de}celeration_fraction of the largest moment the rotors can give about
  /// the tilt axis. That is the shape of the minimum-altitude-loss flip (tools/flip_floor.py):
  /// turn on the rotors with the longest lever while upside down, brake with the others at high
  /// collective once the thrust has a useful vertical component.
  bool altitude_saving_collective = true;
  double saving_acceleration_fraction = 0.6;
  double saving_deceleration_fraction = 0.5;
  /// ... and the share it stops a rotation away from b3_d with (a sweep case's initial rate):
  /// every degree turned the wrong way has to be turned back, with the thrust pointing lower.
  /// Only while the tilt left exceeds heading_after_tilt_rad (on the last degrees it would make
  /// roll and pitch chatter, and the heading manoeuvre with them).
  double saving_reversal_fraction = 1.0;
  /// ... and the share it speeds up with over the first saving_boost_band_rad of a plan that is
  /// (nearly) a half-turn (tilt left above pi - saving_boost_band_rad): the minimum-altitude-loss
  /// flip starts with the largest moment for ~80 ms and only then goes over to the long-lever
  /// rotors alone (tools/flip_floor.py). A band of 0 turns the boost off.
  double saving_boost_fraction = 1.0;
  double saving_boost_band_rad = 10.0 * M_PI / 180.0;
  /// While the plan is a tilt larger than heading_after_tilt_rad, the OCP does not weigh the
  /// yaw-rate error: the fastest tilt (one side of rotors at f_max) has a yaw moment, which the
  /// prioritised feed-forward then gives up. Measured: flip_recovery loses 2.33 m instead of
  /// 2.69 m with tilt fractions 1.33 / 0.9, but diagonal recoveries lose the heading (18 of the
  /// 50 attitude-only sweep cases do not settle within 3.5 s), so it is off by default.
  bool yaw_free_while_tilting = false;
  /// Coast through level at full collective (altitude-saving schedule only): once per
  /// engagement, when the tilt left is below coast_start_angle_rad, the body rate below
  /// coast_rate_rad_s and |T_d| at least coast_thrust_fraction of the rotors' sum (the position
  /// loop asks for all it may have: the vehicle is falling), the plan stops braking the turn and
  /// holds the body rate with every rotor at f_max, until the tilt (now past level) reaches
  /// coast_end_angle_rad or |T_d| drops; then the usual plan brakes it back. Braking the last
  /// degrees of a flip costs collective exactly while it matters most: the minimum-altitude-loss
  /// flip (tools/flip_floor.py) passes level at ~3 rad/s at full thrust. 0 = off. Measured on
  /// flip_recovery: 1.89 m lost instead of 1.94 m (configs/controllers/nmpc.yaml).
  double coast_start_angle_rad = 10.0 * M_PI / 180.0;
  double coast_end_angle_rad = 30.0 * M_PI / 180.0;
  double coast_rate_rad_s = 4.0;
  double coast_thrust_fraction = 0.9;
  /// A coast may also start again, any number of times and at any yaw rate, while |T_d| is at
  /// least coast_thrust_fraction of the rotors' sum, the tilt left is below
  /// coast_start_angle_rad and the roll/pitch rate is at most this [rad/s] (0: off). A vehicle
  /// level but still engaged by the heading error of a yaw spin otherwise levels its last
  /// degrees with bang-bang moments that the allocation pays for with collective (case 29 of
  /// the 100-case sweep: 28-29 N of the 34.9 N asked while falling at 4-5 m/s). Measured: case
  /// 29 loses 6.16 m from 30 m instead of 6.41 m, 1003-case sweep 881 -> 883 (289 and 923 home,
  /// none lost), 100-case sweeps and flip_recovery unchanged.
  double coast_repeat_rate_rad_s = 0.5;
  /// R_U is multiplied by this on the nodes of a plan (>= 1 in practice): U_ss there is the
  /// plan's rotor pattern (one long-lever rotor upside down, all but one braking, all while
  /// coasting), and a heavier U - U_ss cost flies it rather than trading collective for
  /// attitude error, which re-planning every step absorbs anyway.
  double input_weight_factor = 1.0;
  /// A half-turn from rest flies the schedule above instead of the saving_* shares (with the
  /// altitude-saving collective only).
  HalfTurnSchedule half_turn;
  SpinTarget spin;
  SinkCollective sink;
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
  /// Collective thrust to ask for at node k [N] (see the top of this header). With the
  /// altitude-saving schedule it is the request; the allocator of the feed-forward decides what
  /// the moments leave of it.
  std::array<double, kMaxNodes> thrust;
  /// Tilt still to do after node k [rad].
  std::array<double, kMaxNodes> tilt_left;
  double theta_tilt = 0.0;  ///< planned tilt [rad]
  double psi = 0.0;         ///< planned heading change [rad]
  /// SpinTarget applies: every node's attitude reference is R_spin with the rate omega_spin (in
  /// the frame of R_spin: the current spin about its b3), heading and yaw rate free. The path
  /// above is still planned: its moments set the collective (what they need of it), which the
  /// target keeps, without the moments (unless full_collective: then every rotor's f_max).
  bool spin_target = false;
  /// SinkCollective applies (without the spin target, or under it within
  /// spin_target_max_tilt_rad): every node's U_ss is every rotor at f_max, the collective their
  /// sum.
  bool full_collective = false;
  Mat3 R_spin = Mat3::Identity();
  Vec3 omega_spin = Vec3::Zero();
};

/// Angular acceleration [rad/s^2] the rotors can surely give about body axis `a` (unit) at
/// collective thrust `thrust_N`: the largest lambda for which the least-norm allocation of the
/// wrench [T; lambda J a] stays inside [f_min, f_max] (rotors with f_max <= f_min are left out).
/// A feasible point, so an underestimate of the true (linear-programme) maximum; 0 when even the
/// thrust alone does not fit. Gyroscopic terms are ignored (the path starts from the current rate).
double availableAngularAcceleration(const Vehicle& v, const RotorVec& f_min, const RotorVec& f_max,
                                    double thrust_N, const Vec3& a);

/// An estimate of the largest angular acceleration [rad/s^2] about body axis `a` (unit) the rotors'
/// roll/pitch moments can give inside [f_min, f_max], collective and yaw left free: every rotor
/// whose lever turns about `a` at its upper bound, the others at their lower, the smaller of the
/// two directions, over a^T J a. Exact about the principal axes of an airframe symmetric about
/// them (the Firefly's roll and pitch); about other axes it maximises only the moment along `a`
/// and ignores the part across it, so it is high (about 9 % for the Firefly at 15 deg off roll).
/// Gyroscopic terms ignored.
double maxTiltAcceleration(const Vehicle& v, const RotorVec& f_min, const RotorVec& f_max,
                           const Vec3& a);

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
  /// The engagement flies the half-turn schedule (GovernorSettings::half_turn).
  bool halfTurn() const { return half_turn_; }
  /// R_U multiplier for the plan's nodes in the current engagement.
  double inputWeightFactor() const {
    return halfTurn() ? settings_.half_turn.input_weight_factor : settings_.input_weight_factor;
  }
  /// Forgets the engagement and the sticky axis.
  void reset();
  const GovernorSettings& settings() const { return settings_; }

 private:
  /// How one rate profile may change its rate [rad/s^2] and how fast it may go [rad/s].
  struct ProfileLimits {
    double accel = 0.0;      ///< speeding up
    double decel = 0.0;      ///< slowing down toward the goal
    double reverse = 0.0;    ///< stopping a rotation away from the goal
    double boost = 0.0;      ///< speeding up over the first boost_for [rad]
    double boost_for = 0.0;  ///< [rad]
    double v_cap = 0.0;      ///< rate cap [rad/s]
    double lead = 0.0;       ///< braking lead [s] (GovernorSettings::braking_lead_s)
  };
  /// s_k, v_k of a bang-bang profile to `goal` from rate v0. Over the first lim.boost_for [rad]
  /// of the path, speeding up uses lim.boost instead of lim.accel.
  void profile(double goal, double v0, const ProfileLimits& lim,
               std::array<double, GovernedReference::kMaxNodes>* s,
               std::array<double, GovernedReference::kMaxNodes>* v) const;

  /// Sets out->R_spin and out->omega_spin when SpinTarget applies (entered above
  /// exit_angle_rad + kSpinBand and min_rate_rad_s, left below exit_angle_rad or
  /// kSpinLeaveRate x min_rate_rad_s); says whether it does.
  bool spinTarget(const Mat3& R, const Vec3& omega_B, double theta_t, const Vec3& a,
                  const RotorVec& f_min, const RotorVec& f_max, GovernedReference* out);
  static constexpr double kSpinBand = 5.0 * M_PI / 180.0;
  static constexpr double kSpinLeaveRate = 0.8;
  /// The share of maxTiltAcceleration an overshoot is judged against (see
  /// GovernorSettings::overshoot_cross_braking_fraction).
  static constexpr double kOvershootBrakingShare = 0.8;
  /// A turn mostly across its tilt axis whose circle reaches its lowest point within this is not
  /// taken round. Measured from a 30 m hover: without it cases 856 and 39 of the 1003-case sweep
  /// (lowest point 35 and 24 deg ahead) lose 1.38 and 6.45 m instead of 0.82 and 2.47 m; case
  /// 911 (45 deg) is taken round, 3.12 m instead of 7.66 m (docs/experiments.md).
  static constexpr double kRoundBottomAhead = 40.0 * M_PI / 180.0;
  /// ... and whose roll/pitch rate is above this [rad/s] (856 and 39 turn at 16-17 rad/s). A
  /// slow turn does not come back up by itself in time: at a quarter of the gyro range, cases
  /// 883 and 210 (157 and 156 deg, 2.7 and 3.5 rad/s, lowest point 6-10 deg ahead) were stopped
  /// and brought back with the thrust pointing down, 4.89 and 4.30 m lost of the 5 m hover;
  /// taken round, 2.50 and 2.02 m (floor optima 1.93 and 1.25 m).
  static constexpr double kRoundBottomMinRate = 5.0;
  /// Whether GovernorSettings::long_way applies with tilt axis a, b3_d in body axes z_d and tilt
  /// theta_t; if it does, the body axis to go round about (the roll/pitch rate's) in *round_axis.
  /// Not const: a fast turn it leaves to the ordinary plan at its circle's bottom latches
  /// round_bottom_left_, so the same turn braked through the slow rates stays left.
  bool longWayIsBetter(const Vec3& omega_B, const Vec3& a, const Vec3& z_d, double theta_t,
                       const RotorVec& f_min, const RotorVec& f_max, Vec3* round_axis);
  /// The largest tilt [rad] b3 reaches circling the angular momentum (SinkCollective); +inf for a
  /// rate that is not finite, so that the gate fails closed.
  double nutationConeTop(const Mat3& R, const Vec3& omega_B) const;
  /// The sticky axis (world) in the horizontal plane of R's body frame, unit, in *a; false (and
  /// *a untouched) where it is too close to b3 to give a tilt direction.
  bool stickyAxisInBody(const Mat3& R, Vec3* a) const;

  const Vehicle* vehicle_;
  GovernorSettings settings_;
  Vec3 omega_max_;
  double tilt_rate_cap_;  ///< the tilt profile's rate cap: rate_fraction x min(omega_max x, y)
  double dt_;
  int N_;
  int roll_axis_;  ///< body axis (0 or 1) with the smallest inertia perpendicular to b3
  bool engaged_ = false;
  bool have_sticky_ = false;
  bool long_way_ = false;  ///< going round the long way (see GovernorSettings::long_way)
  bool long_way_spun_ = false;  ///< the long way was given up for the spin since reset()
  /// a fast turn near its circle's lowest point was left to the ordinary plan since reset()
  bool round_bottom_left_ = false;
  bool overshoot_ = false;  ///< the approach overshoots (latched; see plan)
  bool coasting_ = false;
  bool coast_used_ = false;
  bool half_turn_ = false;
  bool spinning_ = false;  ///< the spin target applies (with its hysteresis)
  Vec3 sticky_axis_W_ = Vec3::Zero();
  std::array<double, GovernedReference::kMaxNodes> s_t_{}, v_t_{}, s_y_{}, v_y_{};
};

}  // namespace so3nmpc::nmpc
