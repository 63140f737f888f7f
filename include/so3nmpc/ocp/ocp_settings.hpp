#pragma once
// Typed settings of the attitude OCP: horizon, weights, limits, soft-constraint penalties and
// the discretisation. docs/formulation.md gives the reason for every default.
#include <string>

#include "so3nmpc/core/types.hpp"
#include "so3nmpc/integrator/integrator_settings.hpp"
#include "so3nmpc/ocp/state_space.hpp"

namespace so3nmpc::ocp {

/// Diagonal weights of the least-squares cost (the paper's Q_R, Q_omega, Q_T, R_U, and the
/// terminal P_R, P_omega). The cost of one node is the sum of the squared weighted residuals,
/// e.g. h_R = e_R^T diag(Q_R) e_R, with no factor 1/2 and no scaling by the interval length.
struct OcpWeights {
  Vec3 Q_R = Vec3(2000.0, 2000.0, 2000.0);  ///< on e_R (dimensionless, |e_R| = sin angle)
  Vec3 Q_omega = Vec3(10.0, 10.0, 10.0);    ///< on e_omega [1/(rad/s)^2]
  double Q_T = 20.0;                        ///< on sum(f) - |T_d| [1/N^2]
  double R_U = 1.0;                         ///< on f - U_ss [1/N^2]; must be > 0
  /// On e_R at the last node. Large, because a 50 ms horizon is short against the attitude's
  /// time constants: the terminal weight stands in for the cost-to-go (docs/formulation.md).
  Vec3 Q_R_terminal = Vec3(40000.0, 40000.0, 250000.0);
  Vec3 Q_omega_terminal = Vec3(60.0, 60.0, 2700.0);  ///< on e_omega at the last node
};

/// Exact-penalty weights of a soft constraint: l1 * s + 1/2 * l2 * s^2 on its violation s.
struct SoftPenalty {
  double l1 = 0.0;  ///< must be > 0 (a zero weight would make the row hard)
  double l2 = 0.0;  ///< >= 0
};

struct OcpSettings {
  /// Number of shooting intervals N (the paper: 10).
  int num_intervals = 10;
  /// Prediction horizon T_h [s] (the paper: 50 ms); the interval is T_h / N.
  double horizon_s = 0.05;
  OcpWeights weights;
  /// |omega_j| <= omega_max_j at nodes 1..N (soft). Zero entries mean "the vehicle's
  /// omega_max_rad_s" (its gyro range).
  Vec3 omega_max_rad_s = Vec3::Zero();
  bool rate_constraints = true;
  SoftPenalty rate_penalty{1000.0, 100.0};
  /// Terminal cone b3(T_h)^T e3 >= cos(cone_angle_rad) (soft). The bound itself is a node
  /// parameter (NodeParams::cone_cos_min, default cos(cone_angle_rad)) so it can be relaxed.
  bool terminal_cone = true;
  double cone_angle_rad = 60.0 * M_PI / 180.0;
  SoftPenalty cone_penalty{10000.0, 10000.0};
  /// The discrete dynamics of one interval.
  IntegratorSettings integrator;
  /// Coordinates of the Gauss-Newton step (the paper: the 12-element embedding).
  StateSpaceKind state_space = StateSpaceKind::kEuclidean;
};

/// Largest number of shooting intervals accepted (sizes are allocated once, but stay sane).
inline constexpr int kMaxIntervals = 400;

/// Empty if `s` is usable, otherwise a message naming the bad field and its value.
std::string validate(const OcpSettings& s);

}  // namespace so3nmpc::ocp
