#pragma once
// Independent checks of an OcpQp solution: objective and KKT residuals computed from the problem
// data alone, so every solver is judged by the same yardstick. Diagnostic code: it allocates
// temporaries and is not meant for the control path.
#include <Eigen/Core>

#include "so3nmpc/qp/ocp_qp.hpp"

namespace so3nmpc::qp {

/// Infinity-norm residuals of the KKT conditions of an OcpQp (see OcpQpSolution for the
/// multiplier convention). All are >= 0; an exact optimum has all zero.
struct OcpQpResiduals {
  double dynamics = 0.0;           ///< |x_0 - x0|, |x_{k+1} - A x_k - B u_k - b_k|
  double stationarity = 0.0;       ///< gradient of the Lagrangian in u_k and x_k (k >= 1)
  double input_bounds = 0.0;       ///< violation of lbu <= u <= ubu
  double hard_rows = 0.0;          ///< violation of hard general rows
  double slack_mismatch = 0.0;     ///< |slack - max(0, lg - g, g - ug)| on every row
  double dual_feasibility = 0.0;   ///< multiplier on an absent bound, |lam_g| > l1 + l2 s
  double complementarity = 0.0;    ///< multiplier times distance to its bound, slack caps

  /// Largest of all entries.
  double max() const;
};

/// Violation of lo <= value <= hi (0 when inside).
inline double boundViolation(double lo, double value, double hi) {
  const double below = lo - value;
  const double above = value - hi;
  return below > above ? (below > 0.0 ? below : 0.0) : (above > 0.0 ? above : 0.0);
}

/// Full objective of the OCP at (sol.x, sol.u, sol.slack), slack penalties on soft rows included.
double objectiveValue(const OcpQp& qp, const OcpQpSolution& sol);

/// KKT residuals of sol for qp with initial state x0.
OcpQpResiduals computeResiduals(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0,
                                const OcpQpSolution& sol);

}  // namespace so3nmpc::qp
