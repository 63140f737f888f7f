#pragma once
// What flows between the pieces of a cascade: state estimates in, flat references in,
// attitude targets between the position and attitude loops, rotor commands out.
#include <string>

#include "so3nmpc/core/status.hpp"
#include "so3nmpc/core/types.hpp"

namespace so3nmpc {

/// What the controller is told about the vehicle (from the plant's sensors, maybe noisy/late).
struct StateEstimate {
  double t_s = 0.0;
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Mat3 R_WB = Mat3::Identity();
  Vec3 omega_B = Vec3::Zero();
};

/// A flat-output reference sample: position and its derivatives, heading and its derivatives.
struct FlatReference {
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Vec3 a_W = Vec3::Zero();
  Vec3 j_W = Vec3::Zero();  ///< jerk, for the feed-forward body rate
  double yaw_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
};

/// Output of a position loop, input of an attitude loop.
struct AttitudeTarget {
  Mat3 R_d = Mat3::Identity();    ///< desired attitude R_WD
  Vec3 omega_d = Vec3::Zero();    ///< desired body rate, in the desired frame D
  double thrust_N = 0.0;          ///< |T_d|
  bool free_heading = false;      ///< heading is not tracked (rotor failure)
};

/// A command for the rotors plus what the controller has to say about it.
struct RotorCommand {
  RotorVec thrust_N;                         ///< always finite and inside [f_min, f_max]
  ControlStatus status = ControlStatus::kOk;
  int qp_iterations = 0;
  double objective = 0.0;                    ///< optimiser's cost, 0 for non-optimising laws
  double max_slack = 0.0;                    ///< largest soft-constraint relaxation
  /// The attitude loop flew an intermediate reference this step (the NMPC's reference
  /// governor, far from R_d), not the target itself.
  bool governed = false;
  /// ... and that reference was the governor's spin target (a fast spin about b3: one attitude
  /// target with heading and yaw rate free) rather than its path.
  bool spin_target = false;
  /// The thrusts are a recovery law's (the NMPC's recovery from a spin, nmpc/recovery_law.hpp),
  /// not the optimiser's.
  bool recovery_law = false;
  AttitudeTarget target;                     ///< what the attitude loop was asked for
};

/// A complete flight controller: state and reference in, rotor thrusts out.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  /// Called at the controller rate. Must not allocate after the first call.
  virtual RotorCommand update(const StateEstimate& x, const FlatReference& ref) = 0;
  /// Rotor i has been declared failed (by a detector or the caller). Default: ignore.
  virtual void notifyRotorFailure(int /*rotor*/) {}
  virtual void reset() {}
};

}  // namespace so3nmpc
