#pragma once
// Per-node parameters of the attitude OCP: what the vehicle is asked to do at one node of the
// horizon, and which thrusts it may use there. Fixed-size: copying one never allocates.
#include "so3nmpc/core/types.hpp"

namespace so3nmpc::ocp {

struct NodeParams {
  Mat3 R_d = Mat3::Identity();  ///< desired attitude R_WD
  Vec3 omega_d = Vec3::Zero();  ///< desired body rate, in the desired frame D [rad/s]
  double thrust_N = 0.0;        ///< desired collective thrust |T_d| [N]
  RotorVec u_ss;                ///< the thrusts f - U_ss is measured from [N]
  RotorVec f_min;               ///< per-rotor lower bound [N]
  RotorVec f_max;               ///< per-rotor upper bound [N] (0 for a failed rotor)
  /// Heading not tracked: the weight on the body-z component of e_R is dropped.
  bool free_heading = false;
  /// Yaw rate not tracked either: the weight on the body-z component of e_omega is dropped too
  /// (the reference governor's fastest tilt, whose yaw moment the heading then pays for).
  bool free_yaw_rate = false;
  /// Scale of the input weight sqrt(R_U) at this node (> 0): the reference governor's
  /// recovery nodes weigh U - U_ss more, so the rotor pattern of its plan is flown.
  double input_weight_scale = 1.0;
  /// Lower bound of the terminal cone row b3^T e3 (read at the last node only), in [-1, 1].
  double cone_cos_min = 0.5;
};

}  // namespace so3nmpc::ocp
