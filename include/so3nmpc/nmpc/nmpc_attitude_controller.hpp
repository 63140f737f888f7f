#pragma once
// The paper's attitude loop: the RTI NMPC behind the AttitudeController interface.
//
// update() runs the feedback phase for the measured state, then prepares the next step: the
// horizon references are extrapolated from the target along its rate,
// R_d,k = R_d exp((tau + k dt) omega_d^) with tau the time from now to the next step's node 0,
// or, for large errors, planned by the ReferenceGovernor from the predicted attitude. The
// linearisation therefore sees a target one control period old (as in ACADO's and acados' RTI),
// which the extrapolation compensates for a constant-rate target.
// notifyRotorFailure(i): rotor i gets the bound [0, 0]; U_ss = |T_d|/4 on the four rotors that
// remain after also taking out the opposite rotor (the quadrotor that is left flies without a
// yaw-moment bias); the heading is freed: R_d's heading is replaced by the current one (the
// smallest rotation that tilts the current attitude onto b3_d), the yaw component of the
// attitude error weight is dropped, and the governor plans the tilt only. The same happens when
// the position loop sets AttitudeTarget::free_heading.
// While the governor is engaged, U_ss at each node is the thrust set that gives |T_d| and the
// moment the planned path needs (its feed-forward), instead of |T_d|/n: the prioritised
// allocation (control/wrench_allocation.hpp), which under saturation keeps roll and pitch
// first, then the collective, and gives the yaw moment up first, so the fastest tilt (rotors on
// one side at f_max) is what the input cost pulls towards.
#include <memory>
#include <string>

#include "so3nmpc/control/cascade.hpp"
#include "so3nmpc/control/wrench_allocation.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/nmpc/recovery_law.hpp"
#include "so3nmpc/nmpc/reference_governor.hpp"
#include "so3nmpc/nmpc/rti_solver.hpp"
#include "so3nmpc/ocp/attitude_ocp.hpp"

namespace so3nmpc::nmpc {

struct NmpcControllerSettings {
  ocp::OcpSettings ocp;
  RtiSettings rti;
  GovernorSettings governor;
  /// Flown instead of the NMPC's command when the spin target applies (at any step of a
  /// governor engagement, at most once per engagement) to a start inside the law's gates and a
  /// law's rollout recovers within max_predicted_loss_m (nmpc/recovery_law.hpp); every rotor must
  /// work. The law and its rollout read StateEstimate::p_W and v_W (altitude lost, sink rate):
  /// a caller that leaves them at zero gets a rollout from rest and no altitude bookkeeping.
  RecoveryLawSettings recovery_law;
  /// Time between update() calls [s]. The previous solution is shifted by
  /// round(period / interval) intervals (at least one). 0 = measure it from consecutive
  /// StateEstimate::t_s (one interval until two increasing times have been seen).
  double control_period_s = 0.0;
  /// A measured attitude this far from the one the last preparation predicted for now (a
  /// knock, a flip, an estimator reset) re-seeds the iterate at the measurement and re-plans
  /// (references, governor, linearisation) before the feedback, at the price of a second
  /// preparation in that step: the prepared QP is linearised about a state that is not there and
  /// with references planned from it, so its answer would be one step late. Measured on
  /// flip_recovery: the first useful command 5 ms after the flip is seen instead of 10 ms, 0.07 m
  /// less altitude lost. 0 = never [rad].
  double replan_angle_rad = 20.0 * M_PI / 180.0;
};

/// Empty if `s` is usable, otherwise a message naming the bad field and its value.
std::string validate(const NmpcControllerSettings& s);

/// What the last update() did, beyond the RotorCommand.
struct NmpcStepInfo {
  RtiResult rti;  ///< feedback result (status, QP iterations, slack, clipping)
  double feedback_time_s = 0.0;
  double prepare_time_s = 0.0;  ///< the preparation done after the feedback, for the next step
  /// The references prepared after the feedback, for the next step, come from the governor
  /// (RotorCommand::governed and spin_target say what the returned command itself flew).
  bool governor_engaged = false;
  /// ... with the spin target (GovernorSettings::spin) instead of its path.
  bool spin_target = false;
  /// The returned command is the recovery law's (recovery_law: its index in the family), not
  /// the NMPC's; recovery_prediction is the best rollout so far (the chosen one while flying),
  /// its loss counted from the altitude where the choice began.
  int recovery_law = -1;
  RecoveryPrediction recovery_prediction;
  /// This step's measurement was replan_angle_rad or more off the prediction: re-planned first.
  bool replanned = false;
  bool target_rejected = false;  ///< the target was unusable; the last good one was used
  /// Some node parameters built for the next step were not usable (never expected: then the
  /// previous ones stay); reported as kInvalidInput.
  bool references_rejected = false;
};

class NmpcAttitudeController final : public AttitudeController {
 public:
  /// Keeps a pointer to `vehicle`, which must outlive the controller. Allocates everything.
  /// Throws std::invalid_argument naming the bad field of `s`.
  explicit NmpcAttitudeController(const Vehicle& vehicle, const NmpcControllerSettings& s = {});
  NmpcAttitudeController(const Vehicle&& vehicle, const NmpcControllerSettings& s = {}) = delete;

  std::string name() const override { return "nmpc"; }
  /// Allocation-free. The status is the RTI status, or kInvalidInput for an unusable target.
  RotorCommand update(const StateEstimate& x, const AttitudeTarget& target) override;
  void notifyRotorFailure(int rotor) override;
  /// Forgets the iterate, the governor's state and any failed rotors.
  void reset() override;

  const NmpcStepInfo& lastStep() const { return info_; }
  const RtiSolver& solver() const { return solver_; }
  const ocp::AttitudeOcp& ocp() const { return ocp_; }
  const NmpcControllerSettings& settings() const { return settings_; }
  bool rotorFailed(int rotor) const;

  /// A recovery law in flight is given up once the vehicle is this much more below where the
  /// choice began than recovery_law.max_predicted_loss_m [m], or still not level this long
  /// after the predicted time [s] (the rollout has no drag, delay or noise). With the default
  /// trusted loss (6.5 m) the altitude abort comes at 7.5 m: from the sweep's 5 m hover only
  /// the time abort can act before the ground.
  static constexpr double kLawAbortLoss_m = 1.0;
  static constexpr double kLawAbortTime_s = 0.5;

 private:
  bool usableTarget(const AttitudeTarget& t) const;
  /// Node parameters for a target, with the horizon starting tau seconds after the target's
  /// time, planned from the anchor state (R, omega).
  void setReferences(const AttitudeTarget& t, double tau, const Mat3& R, const Vec3& omega);
  void updateBounds();
  /// Chooses, flies or ends the recovery law (see NmpcControllerSettings::recovery_law),
  /// replacing cmd's thrusts while one flies.
  void flyRecoveryLaw(const StateEstimate& est, bool governed, bool spin_target,
                      RotorCommand* cmd);
  /// U_ss for node k of a governed plan: the prioritised allocation of |T_d| and the moment
  /// J alpha + omega x J omega of the path, inside the bounds.
  void feedForwardThrusts(int k, double thrust_N, RotorVec* u_ss);

  const Vehicle* vehicle_;
  NmpcControllerSettings settings_;
  ocp::AttitudeOcp ocp_;
  RtiSolver solver_;
  ReferenceGovernor governor_;
  int shift_;
  bool measure_period_;
  double last_t_s_ = 0.0;
  bool have_last_t_ = false;
  int roll_axis_ = 0;  ///< body axis with the smallest inertia perpendicular to b3
  GovernedReference plan_;
  NmpcStepInfo info_;
  AttitudeTarget last_target_;
  bool have_target_ = false;
  std::array<bool, kMaxRotors> failed_{};
  RotorVec f_min_, f_max_;
  RotorVec u_;
  /// Allocation of the governed path's wrench; failed rotors and their opposites get [0, 0].
  WrenchAllocator allocator_;
  RecoveryLaw recovery_;
  /// Per governor engagement: idle, then (at most once) choosing over a few steps, flying the
  /// chosen law, done.
  enum class RecoveryPhase { kIdle, kChoosing, kFlying, kDone };
  RecoveryPhase recovery_phase_ = RecoveryPhase::kIdle;
  int recovery_next_ = 0;        ///< the next law to roll out while choosing
  double recovery_z0_ = 0.0;     ///< altitude when the choice began [m]
  double recovery_flown_s_ = 0.0;  ///< time the chosen law has flown [s]
  bool recovery_long_way_ = true;  ///< the flying law may still take the long way
  RecoveryPrediction recovery_prediction_;  ///< the best so far; the chosen one once flying
  RotorVec last_command_;        ///< the rotors' best guess at the next rollout's start
};

/// Creates the controller (convenience for factories).
std::unique_ptr<AttitudeController> makeNmpcAttitudeController(
    const Vehicle& vehicle, const NmpcControllerSettings& s = {});

}  // namespace so3nmpc::nmpc
