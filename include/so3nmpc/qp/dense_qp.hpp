#pragma once
// Data of a dense convex QP and the outcome codes of its solvers.
//
//   minimise   ½ xᵀ H x + gᵀ x
//   subject to lb  ≤ x   ≤ ub      (simple bounds, one per variable)
//              lbA ≤ A x ≤ ubA     (general constraints, one per row of A)
//
// H is symmetric positive semidefinite (it may be singular). Bounds may be ±inf (absent side) and a
// lower bound equal to its upper bound makes an equality. The caller sizes the object once and
// overwrites the members in place every control step, so filling it never allocates.
#include <Eigen/Core>

namespace so3nmpc::qp {

/// A dense QP in the form above. Members are public: callers write H, g, A and the bounds directly.
struct DenseQp {
  /// Allocates nv×nv H = 0, g = 0, nc×nv A = 0, lb = lbA = -inf, ub = ubA = +inf.
  /// Throws std::invalid_argument if nv < 1 or nc < 0.
  DenseQp(int nv, int nc);

  /// Number of variables.
  int nv() const { return nv_; }
  /// Number of general (row) constraints.
  int nc() const { return nc_; }

  Eigen::MatrixXd H;    ///< nv×nv symmetric PSD Hessian
  Eigen::VectorXd g;    ///< nv linear term
  Eigen::MatrixXd A;    ///< nc×nv constraint matrix
  Eigen::VectorXd lb;   ///< nv lower variable bounds (-inf: none)
  Eigen::VectorXd ub;   ///< nv upper variable bounds (+inf: none)
  Eigen::VectorXd lbA;  ///< nc lower row bounds (-inf: none)
  Eigen::VectorXd ubA;  ///< nc upper row bounds (+inf: none)

 private:
  int nv_;
  int nc_;
};

/// Outcome of a QP solve.
enum class QpStatus {
  kSolved = 0,          ///< KKT conditions met to the solver's tolerances
  kInfeasible = 1,      ///< the constraints admit no point (a Farkas certificate was found)
  kIterationLimit = 2,  ///< the iteration budget ran out before optimality
  kInvalidInput = 3,    ///< wrong sizes, non-finite data, lb > ub, asymmetric or indefinite H
};

/// Lower-case name of a status, e.g. "iteration_limit".
const char* toString(QpStatus s);

}  // namespace so3nmpc::qp
