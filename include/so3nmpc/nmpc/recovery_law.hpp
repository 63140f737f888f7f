#pragma once
// A recovery law for the spins the NMPC's 50 ms horizon cannot plan: a family of simple
// feedback laws on the rigid body, each rolled out on the model over a couple of seconds when
// the governor's spin target applies to a start inside the gates below (at most once per
// engagement), the one that loses the least altitude flown directly if its rollout recovers
// within a trusted loss; the NMPC takes over again near level. The rollout scores the law flown
// until level and no longer sinking, while the controller hands back at exit_tilt_rad, sinking
// or not: the NMPC's cascade arrests the rest of the sink (case 206, before the long-way laws:
// 0.6 m of the 3.25 m the chosen law's rollout predicted came after the hand-back).
//
// Why. Tilted beyond 90 deg and spinning at 3-6 rad/s about b3, the least-loss recoveries
// (tools/recovery_floor.py) keep their roll/pitch rate and let the gyroscopic coupling brake the
// spin, where the NMPC under the spin target brakes the roll/pitch turn and stalls at 120-150
// deg: sweep case 206 (104 deg, (-9.2, 11.2, -3.7) rad/s) loses 5.60 m from a 30 m hover, its
// best law 2.93 m. The law alone is worse on most spins (the 1003-case sweep with one fixed law
// brings 641-717 cases home, 886 with the spin target), and its loss can be predicted (the
// rollout) while the NMPC's cannot, so a law is flown only when its rollout says it recovers
// within max_predicted_loss_m.
//
// Each law (gains k_p, rate fraction c, k_d, k_v, yaw weight w_y, gyroscopic cancellation), with
// u = R^T e3 the world's up in the body frame and theta = angle(u, e3):
//   omega_des = a min(k_p theta, sqrt(2 c alpha_max theta) [, c alpha_max / |omega_z|]),
//     a = (e3 x u) / |e3 x u|: a rate that turns b3 up with a bang-bang bound, slower while
//     spinning if the gyroscopic term is cancelled (so the turn is one the rotors can hold);
//   the long way (long_way_gain g_l >= 1): from the law's start, while b3 is below the horizon
//     and the rate turns it away from up (omega . a < 0),
//     omega_des = g_l (omega_x, omega_y, 0) instead: the turn is carried on (a little faster)
//     past its lowest point and comes up the other side, the way the least-loss recoveries go
//     (tools/recovery_floor.py on case 573, 134 deg turning away at 7.4 rad/s with 3.5 rad/s of
//     spin: on past 169 deg with one rotor on, level at 0.6 s, 2.25 m), where braking the turn
//     first costs the time the thrust points down. Once that ends the law is a short-way one for
//     good (a latch the caller carries): a turn that comes up and is tipped back down through
//     the horizon by the gyroscopic terms must not be carried down again. (A turn away that
//     is slow carries on slowly, with the thrust off: from 110-170 deg at 0.05-0.5 rad/s such a
//     law never levels; its rollout says so and it is not chosen. A 0.3 rad/s margin on the
//     turn rate lost case 633, which starts turning away at 0.8 rad/s across 8.2 rad/s.);
//   M = J (k_d (omega_des - omega) - omega x omega_des) + omega x J omega   (cancelled), or
//   M = k_d J (omega_des - omega)   (momentum damping: the gyroscopic terms are left to act),
//     each component clipped to what the rotors give about that axis;
//   T = min(m (g - k_v v_z) / u_z, n f_max) with u_z > 0.2, else none (thrust pointing down
//     pushes the vehicle down);
//   rotor thrusts: box-bounded weighted least squares of [T; M] with weights
//     (1 or 0.05 when T = 0, 20, 20, w_y) on the raw residuals [N, N m] (one allocator weight
//     serves roll and pitch: 20 on the axis with the larger range, 23.1 on the Firefly's pitch).
// A rollout counts as levelled once the tilt is under exit_tilt_rad and the sink under 5 cm/s.
#include <limits>
#include <vector>

#include "so3nmpc/control/wrench_allocation.hpp"
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc::nmpc {

struct RecoveryLawGains {
  double kp_per_s = 4.0;
  double rate_fraction = 0.3;  ///< c: share of alpha_max in the rate's braking bound
  double kd_per_s = 15.0;
  double kv_per_s = 8.0;
  double yaw_weight = 1.0;     ///< w_y
  bool cancel_gyroscopic = true;
  /// g_l: 0 = off, else in [1, 3]: from the start, below the horizon and turning away from up,
  /// the law flies g_l times its roll/pitch rate on (the long way round) instead of braking it
  /// (below 1 it would brake the turn with the thrust off and never level).
  double long_way_gain = 0.0;
};

struct RecoveryLawSettings {
  bool enabled = true;
  /// A law is flown only if its rollout levels (tilt under exit_tilt_rad, no longer sinking)
  /// within rollout_s having lost at most this much altitude [m]. More than the sweep's 5 m
  /// hover on purpose: the rollout flies the law to the end, the flight hands back to the NMPC
  /// at exit_tilt_rad, which arrests the sink at full collective, and loses less (sweep cases
  /// 388 and 743: 6.07 and 5.62 m predicted, 3.92 and 4.65 m lost; 206: 0.6 m less; not always
  /// enough: 573 with the short-way laws alone, 6.0 m predicted, crashes). At 4.5 m (until session
  /// 14) both crashed; at 6.5 the 1003-case sweep brings 900 home instead of 898 (noisy 894
  /// instead of 891, seed 2 906 instead of 903, none lost), while a few cases the NMPC did
  /// better now fly a law (+1.7 m in all over 14 changed cases; 319: 3.06 -> 4.05 m).
  double max_predicted_loss_m = 6.5;
  /// ... and only for a spin about b3 of at most this [rad/s]. Faster, the NMPC's spin target
  /// is kept: the law levels such spins with the collective the sink asks for while b3 is still
  /// far from up, which throws the vehicle sideways (measured: ten 1003-case sweep starts
  /// spinning at 11-16 rad/s, home with the spin target, thrown 18-29 m instead of 6-13 m and
  /// not home within the window), and what the rollout predicts there is only the altitude.
  double max_spin_rad_s = 6.0;
  /// ... and only with b3 tilted more than this from up [rad]: well below the horizon, where the
  /// thrust pushes the vehicle down and the NMPC's stall costs altitude. Measured against the
  /// NMPC alone on the 1003-case sweep: chosen at any tilt, the law lost 25.1 m more altitude
  /// in all over the 119 changed cases that start above the horizon; chosen beyond 90 deg,
  /// 15.5 m more over the 87 chosen at 90-100 deg (mostly turning down through the horizon,
  /// which the NMPC handles) and 11.6 m less over the 101 chosen beyond 100 deg.
  double min_tilt_rad = 100.0 * M_PI / 180.0;
  /// Below this tilt the NMPC (and its governor, which brakes the remaining spin) takes over.
  double exit_tilt_rad = 20.0 * M_PI / 180.0;
  double rollout_s = 2.0;
  /// Command interval of the rollout [s] (held, as the control loop holds its commands); the
  /// dynamics are integrated in substeps of at most 1 ms.
  double rollout_step_s = 0.005;
  /// The controller rolls out this many laws per control step while choosing (the family of 32
  /// takes 6 steps, ~1 ms each), plus the best so far again from that step's state; the best so
  /// far flies meanwhile (laws 0 and 1, see defaultRecoveryFamily, are in the first step).
  int laws_per_step = 6;
  /// The candidate laws: empty = defaultRecoveryFamily().
  std::vector<RecoveryLawGains> family;
};

/// The 32 laws: 24 the short way, k_p in {4, 8}, c in {0.6, 0.3}, w_y in {1, 6, 30},
/// cancellation on and off, k_d = 15, k_v = 8 (the family tools/recovery_floor.py starts from,
/// its two values of k_d and k_v narrowed to the ones that won); 8 the long way, the same k_p, c
/// and cancellation at w_y = 1, g_l = 1.15 (cases 573, 633 and 786 of the 1003-case sweep, each
/// flown from 30 m with all eight at one gain: g_l = 1.0 leaves 633 at 5.4 m, 1.3 leaves 786 at
/// 6.6 m, 1.15 gets all three within 3.6 m). Law 0 is the short way's most frequent winner
/// (k_p 4, c 0.6, w_y 1, cancelled), law 1 its long-way twin without the cancellation, so both
/// ways are rolled out (and can fly) from the choice's first step.
std::vector<RecoveryLawGains> defaultRecoveryFamily();

/// Empty if usable, else a message naming the field and value.
std::string validate(const RecoveryLawSettings& s);

/// What a rollout predicts for one law.
struct RecoveryPrediction {
  int law = -1;                      ///< index into the family; -1: none recovers
  double loss_m = 0.0;               ///< altitude lost before the lowest point
  double time_s = 0.0;               ///< when it levelled and stopped sinking
};

class RecoveryLaw {
 public:
  /// Keeps a pointer to `vehicle`. Allocates everything; throws std::invalid_argument naming
  /// the bad field of `s`.
  RecoveryLaw(const Vehicle& vehicle, const RecoveryLawSettings& s);

  const RecoveryLawSettings& settings() const { return settings_; }
  int familySize() const { return static_cast<int>(family_.size()); }

  /// Rotor thrusts of law `law` for attitude R, body rate omega, vertical speed v_z [m/s].
  /// *long_way, the latch of the law being flown (true when it starts): the long way may still
  /// be taken; set false once it has ended (or never applied), for good. A law chosen anew
  /// starts with its own open latch, as its rollout did. Finite and inside [f_min, f_max];
  /// allocation-free.
  RotorVec command(int law, const Mat3& R, const Vec3& omega_B, double v_z, bool* long_way);

  /// Rolls law `law` out from (R, omega, v_z) with the rotors at `f_now` and the long-way latch
  /// at `long_way` (see command): the loss and time if it levels within rollout_s, else (or
  /// once it has lost more than give_up_loss_m) law = -1. Allocation-free.
  RecoveryPrediction predict(int law, const Mat3& R, const Vec3& omega_B, double v_z,
                             const RotorVec& f_now,
                             double give_up_loss_m = std::numeric_limits<double>::infinity(),
                             bool long_way = true);
  /// One step of a choice: rolls law `law` out, bounded by give_up_loss_m and by *best (losses
  /// counted with lost_m already gone), and makes it *best if it loses less. False, with nothing
  /// rolled out, once no law can do better any more. Allocation-free.
  bool consider(int law, const Mat3& R, const Vec3& omega_B, double v_z, const RotorVec& f_now,
                double lost_m, double give_up_loss_m, RecoveryPrediction* best,
                bool long_way = true);
  /// The family member that loses the least, among those losing at most give_up_loss_m
  /// (law = -1 if none levels within rollout_s). Rollouts stop once they lose more than the
  /// best so far.
  RecoveryPrediction choose(const Mat3& R, const Vec3& omega_B, double v_z, const RotorVec& f_now,
                            double give_up_loss_m = std::numeric_limits<double>::infinity());

 private:
  RotorVec commandFromUp(int law, const Vec3& up_B, const Vec3& omega_B, double v_z,
                         bool* long_way);

  const Vehicle* vehicle_;
  RecoveryLawSettings settings_;
  std::vector<RecoveryLawGains> family_;
  /// Per law: the allocators for thrust weight 1 and for 0.05 (no collective).
  std::vector<WrenchAllocator> thrusting_, coasting_;
  Vec3 M_max_ = Vec3::Zero();  ///< the largest moment about each body axis
  double alpha_max_ = 0.0;     ///< roll/pitch angular acceleration scale [rad/s^2]
};

}  // namespace so3nmpc::nmpc
