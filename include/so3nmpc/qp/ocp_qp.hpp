#pragma once
// The structured QP an NMPC step hands to a QP solver: a linear-quadratic optimal-control
// problem over N stages with hard input bounds and general (optionally soft) stage rows.
//
//   min  sum_{k=0}^{N-1} [ 1/2 x_k'Q_k x_k + u_k'S_k x_k + 1/2 u_k'R_k u_k + q_k'x_k + r_k'u_k ]
//        + 1/2 x_N'Q_N x_N + q_N'x_N + sum_rows_soft ( l1 s + 1/2 l2 s^2 )
//   s.t. x_0 = x0 (given at solve time),  x_{k+1} = A_k x_k + B_k u_k + b_k,
//        lbu_k <= u_k <= ubu_k,
//        lg_k - s_k <= C_k x_k + D_k u_k <= ug_k + s_k,  s_k >= 0,  s = 0 on hard rows.
//
// A general row is soft when its l1 weight is > 0. Infinite bounds (+-inf) mean "no bound".
// Dimensions are fixed by OcpQpDims; the problem is sized once and filled in place.
#include <Eigen/Core>
#include <vector>

#include "so3nmpc/qp/dense_qp.hpp"

namespace so3nmpc::qp {

/// Sizes of an OcpQp: horizon, state and input sizes, and general rows per stage.
struct OcpQpDims {
  int N = 0;            ///< number of stages (inputs u_0..u_{N-1}, states x_0..x_N)
  int nx = 0;           ///< state size
  int nu = 0;           ///< input size
  std::vector<int> ng;  ///< general constraint rows at stage k = 0..N (size N+1)

  /// Total number of general rows over all stages.
  int ngTotal() const;
  /// Throws std::invalid_argument naming the bad field when the sizes are unusable.
  void validate() const;
};

/// Two OcpQpDims describe the same problem layout.
bool operator==(const OcpQpDims& a, const OcpQpDims& b);
inline bool operator!=(const OcpQpDims& a, const OcpQpDims& b) { return !(a == b); }

/// Problem data. The constructor sizes every member; callers overwrite the values in place.
/// Defaults: all matrices and vectors zero, bounds +-inf (unbounded), l1 = l2 = 0 (hard rows).
/// R_k must be filled with a positive-definite matrix, Q_k with a positive semi-definite one.
struct OcpQp {
  /// Throws std::invalid_argument (via OcpQpDims::validate) for unusable sizes.
  explicit OcpQp(const OcpQpDims& d);

  OcpQpDims dims;
  /// Dynamics x_{k+1} = A[k] x_k + B[k] u_k + b[k], k = 0..N-1.
  std::vector<Eigen::MatrixXd> A, B;
  std::vector<Eigen::VectorXd> b;
  /// Stage cost at k = 0..N (S, R, r exist at k = N with full size but are not used there).
  std::vector<Eigen::MatrixXd> Q, S, R;
  std::vector<Eigen::VectorXd> q, r;
  /// Hard input bounds, k = 0..N-1.
  std::vector<Eigen::VectorXd> lbu, ubu;
  /// General rows lg <= C x_k + D u_k <= ug at k = 0..N (D exists at k = N but is not used);
  /// l1 > 0 makes a row soft with penalty l1 s + 1/2 l2 s^2 on its violation s.
  std::vector<Eigen::MatrixXd> C, D;
  std::vector<Eigen::VectorXd> lg, ug, l1, l2;
};

/// Primal and dual solution of an OcpQp. Sized once; solvers write it in place.
///
/// Multiplier convention (Lagrangian  f + sum pi_k'(A x_k + B u_k + b_k - x_{k+1})
///   - sum lam_u_k'u_k - sum lam_g_k'(C x_k + D u_k)):
/// lam_u > 0 at an active lower bound, < 0 at an active upper bound; lam_g likewise per row;
/// on a soft row |lam_g| <= l1 + l2 s, with equality when the row is relaxed (s > 0).
struct OcpQpSolution {
  explicit OcpQpSolution(const OcpQpDims& d);

  std::vector<Eigen::VectorXd> x;      ///< states x_0..x_N
  std::vector<Eigen::VectorXd> u;      ///< inputs u_0..u_{N-1}
  std::vector<Eigen::VectorXd> slack;  ///< row violation s >= 0 at k = 0..N (ng[k] each)
  std::vector<Eigen::VectorXd> pi;     ///< dynamics multipliers, k = 0..N-1 (for x_{k+1})
  std::vector<Eigen::VectorXd> lam_u;  ///< signed input-bound multipliers, k = 0..N-1
  std::vector<Eigen::VectorXd> lam_g;  ///< signed general-row multipliers, k = 0..N
  QpStatus status = QpStatus::kInvalidInput;
  int iterations = 0;      ///< iterations of the underlying solver in the last solve
  double objective = 0.0;  ///< full OCP objective including slack penalties
  double max_slack = 0.0;  ///< largest row violation over all rows
  int relaxed_rows = 0;    ///< soft rows whose violation exceeds the solver's slack tolerance
};

/// A general row is soft when its l1 weight is positive.
inline bool isSoftRow(double l1) { return l1 > 0.0; }

}  // namespace so3nmpc::qp
