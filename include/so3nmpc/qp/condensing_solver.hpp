#pragma once
// OcpQp solver by condensing (the paper's route): the states are eliminated,
// x_k = Phi_k x0 + sum_{j<k} Gamma_{k,j} u_j + c_k, leaving a dense QP in the inputs plus one slack
// per general row, which DenseQpSolver (Goldfarb-Idnani, warm-started) solves.
//
// prepare() builds everything that does not depend on x0 with O(N^2) block recursions (no dense
// inverses): the Hessian, the condensed constraint matrix, and the parts of the gradient and row
// bounds that are linear in x0. With presolve_in_prepare it also solves the condensed QP once at
// the previous x0, so the Cholesky factor of the Hessian and a warm active set are ready before
// the state is measured. solve(x0) then only forms g = g0 + G_x x0 and the shifted row bounds,
// calls DenseQpSolver::solve(qp, DenseQpReuse::kHessianAndConstraints) (H, the constraint matrix
// and, if the presolve's active set is still valid, its factor are reused) and expands x_k by
// simulation.
//
// OcpQpSolution::iterations counts active-set changes (DenseQpSolver::iterations()): those of
// the presolve in prepare() plus those of solve(), since together they move the active set from
// the last step's to this one's (the presolve's are reported by the first solve() after
// prepare() only). With presolve_in_prepare, solve() itself often needs none.
//
// Dense layout: variables [u_0 .. u_{N-1}, s_1 .. s_ng] (one slack per general row; the slack of
// a hard row is fixed to 0 by lb = ub = 0), rows
//   soft row:  G u + s >= lg - C Phi x0 - C c   and   G u - s <= ug - C Phi x0 - C c,
//   hard row:  lg' <= G u <= ug' (one dense row; its twin row is left empty and unbounded).
#include <Eigen/Core>
#include <memory>

#include "so3nmpc/qp/dense_qp_solver.hpp"
#include "so3nmpc/qp/ocp_qp_solver.hpp"

namespace so3nmpc::qp {

/// Tuning of CondensingSolver.
struct CondensingSettings {
  DenseQpSettings dense;            ///< passed to the DenseQpSolver
  bool presolve_in_prepare = true;  ///< factorise and warm the active set in prepare() (above)
  double slack_tolerance = 1e-6;    ///< a soft row counts as relaxed above this violation
};

/// Condensing OcpQp solver. Allocates only in the constructor.
class CondensingSolver final : public OcpQpSolver {
 public:
  /// Throws std::invalid_argument for unusable dims or settings.
  explicit CondensingSolver(const OcpQpDims& dims, const CondensingSettings& settings = {});
  ~CondensingSolver() override;
  CondensingSolver(const CondensingSolver&) = delete;
  CondensingSolver& operator=(const CondensingSolver&) = delete;

  void prepare(const OcpQp& qp) override;
  QpStatus solve(const Eigen::Ref<const Eigen::VectorXd>& x0, OcpQpSolution* sol) override;
  void resetWarmStart() override;
  const char* name() const override { return "condensing"; }

  const CondensingSettings& settings() const { return settings_; }
  /// The condensed QP as last handed to the dense solver (for inspection and tests).
  const DenseQp& denseQp() const;
  /// The dense solver (its message() explains a failed status).
  const DenseQpSolver& denseSolver() const;

 private:
  struct Workspace;
  OcpQpDims dims_;
  CondensingSettings settings_;
  std::unique_ptr<Workspace> ws_;
};

}  // namespace so3nmpc::qp
