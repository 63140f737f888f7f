#pragma once
// OcpQp solver: a primal-dual interior-point method (Mehrotra predictor-corrector) whose Newton
// systems are solved by a Riccati recursion over the stages, O(N (nx^3 + nx^2 nu)) per iteration,
// in the style of HPIPM. Soft rows carry one slack per finite side (lower/upper), kept inside
// the barrier and eliminated stage-wise before the recursion, so the recursion only sees a
// modified stage Hessian. Everything depends on x0, so prepare() only checks the data and all
// work happens in solve(). Warm start (copying the last primal-dual point, pushed off the
// boundary) is available but weak, as for any interior-point method: the iterates must
// re-centre. On slowly varying RTI problems it saves ~30 % of the iterations; after an abrupt
// change it can double them, so it is off by default (docs/qp.md has the numbers).
// Infeasible hard rows are detected heuristically (diverging multipliers), not by a certificate.
#include <Eigen/Core>
#include <memory>

#include "so3nmpc/qp/ocp_qp_solver.hpp"

namespace so3nmpc::qp {

/// Tuning of RiccatiSolver. Defaults suit NMPC problems scaled to O(1)..O(1e3).
struct RiccatiSettings {
  int max_iterations = 50;            ///< interior-point iterations before kIterationLimit
  /// Convergence: |grad of Lagrangian|_inf <= tol_stationarity * scale with
  /// scale = max(1, |q|_inf, |r|_inf, max l1, largest multiplier), and absolute
  /// |dynamics and inequality residuals|_inf <= tol_feasibility and largest
  /// slack * multiplier product <= tol_complementarity.
  double tol_stationarity = 1e-9;
  double tol_feasibility = 1e-9;
  double tol_complementarity = 1e-10;
  double init_slack = 1.0;            ///< cold start: inequality slacks are at least this
  double init_mu = 1.0;               ///< cold start: multipliers are init_mu / slack
  double step_fraction = 0.995;       ///< fraction of the step to the boundary taken
  bool warm_start = false;            ///< start from the previous solution (see header comment)
  double warm_start_floor = 1e-3;     ///< warm start: slacks and multipliers raised to this
  double slack_tolerance = 1e-6;      ///< a soft row counts as relaxed above this violation
  /// A multiplier above this means the hard rows are infeasible (the IPM's multipliers diverge
  /// on an empty feasible set); the solve stops with kInfeasible.
  double divergence_multiplier = 1e12;
  /// When the Newton matrix stops being numerically positive definite (barrier weights beyond
  /// double precision) the iterate is accepted as solved if it meets the tolerances times this.
  double precision_floor_factor = 100.0;
};

/// Riccati-based interior-point OcpQp solver. Allocates only in the constructor.
class RiccatiSolver final : public OcpQpSolver {
 public:
  /// Throws std::invalid_argument for unusable dims or settings.
  explicit RiccatiSolver(const OcpQpDims& dims, const RiccatiSettings& settings = {});
  ~RiccatiSolver() override;
  RiccatiSolver(const RiccatiSolver&) = delete;
  RiccatiSolver& operator=(const RiccatiSolver&) = delete;

  void prepare(const OcpQp& qp) override;
  QpStatus solve(const Eigen::Ref<const Eigen::VectorXd>& x0, OcpQpSolution* sol) override;
  void resetWarmStart() override;
  const char* name() const override { return "riccati"; }

  const RiccatiSettings& settings() const { return settings_; }

 private:
  struct Workspace;
  OcpQpDims dims_;
  RiccatiSettings settings_;
  std::unique_ptr<Workspace> ws_;
};

}  // namespace so3nmpc::qp
