#pragma once
// Dense QP solver: Goldfarb–Idnani dual active set, with a proximal-point outer loop for
// singular Hessians.
//
// Why this algorithm. The NMPC hands over small (≈50–150 variables, ≈100–200 constraints),
// strictly convex, condensed QPs whose active set changes little from one control step to the
// next. A dual active-set method fits that case best:
//  * it starts from the unconstrained minimiser, so it needs no feasible initial point (no
//    phase 1) and every iterate is dual feasible;
//  * each iteration is O(n²): the factor J = L⁻ᵀQ, R of the active set is updated by Givens
//    rotations, the Cholesky factor of H is computed once (and reused when H is unchanged, as in
//    the RTI feedback phase);
//  * the objective strictly increases from one active set to the next, so the method cannot
//    cycle, even at degenerate vertices or with dependent constraints (these give dual-only
//    "partial" steps that drop a constraint, never a repeated set);
//  * infeasibility is detected exactly where it appears: a violated constraint whose normal is a
//    non-positive combination of the active normals is a Farkas certificate;
//  * warm start is natural: the previous active set is re-factorised, its equality-constrained
//    solution computed, constraints with negative multipliers are dropped, and the dual
//    iteration continues from that dual-feasible point; an unchanged active set costs no
//    iteration at all. When only g and the bounds changed (DenseQpReuse::kHessianAndConstraints,
//    the RTI feedback) the previous factor itself is reused and not even re-factorised.
// Goldfarb–Idnani needs H ≻ 0. When the Cholesky factorisation of H shows it singular or too
// ill-conditioned, the solver runs the proximal-point method
//     x_{k+1} = argmin ½xᵀHx + gᵀx + ρ/2 ‖x − x_k‖²   (same constraints),
// each subproblem strictly convex and warm-started from the previous one's active set (usually
// unchanged, so an outer step costs O(n²)). It converges to a solution of the PSD problem (for
// LP-like directions in finitely many steps); the stationarity residual of x_{k+1} for the
// original problem is exactly ρ‖x_{k+1} − x_k‖, which is the stopping test. A step repeated
// exactly on an unchanged active set is a ray of zero curvature: the centre jumps along it to
// the first constraint it meets, or, if none, the QP is reported unbounded (kIterationLimit).
//
// Multiplier sign convention (also used by kkt()):
//     H x + g + yBounds + Aᵀ yConstraints = 0,
// y_i ≥ 0 when the upper side of constraint i is active, y_i ≤ 0 when the lower side is active,
// y_i = 0 when it is inactive (equalities: either sign).
#include <Eigen/Core>
#include <array>

#include "so3nmpc/qp/dense_qp.hpp"
#include "so3nmpc/qp/detail/active_set_factor.hpp"

namespace so3nmpc::qp {

/// Solver options. Tolerances are dimensionless unless stated.
struct DenseQpSettings {
  /// Budget of active-set changes (each added or dropped constraint) per solve, summed over all
  /// proximal iterations.
  int max_iterations = 1000;
  /// Budget of proximal-point outer iterations per solve (only used when H is singular).
  int max_prox_iterations = 5000;
  /// A constraint counts as violated when it is off by more than this times max(1, |bound|).
  double primal_tolerance = 1e-9;
  /// A multiplier of the re-factorised warm-start set below −tol·max(1, max|u|) marks its
  /// constraint for dropping.
  double dual_tolerance = 1e-10;
  /// A new normal is linearly dependent on the active ones when the part of its image outside
  /// the active span is below this fraction of the whole (‖d₂‖ ≤ tol·‖d‖).
  double dependency_tolerance = 1e-10;
  /// H is used as is (no proximal loop) when every Cholesky pivot of H is at least this times its
  /// largest diagonal entry; otherwise it is treated as singular.
  double positive_definite_tolerance = 1e-10;
  /// Proximal weight ρ relative to the largest diagonal entry of H (relative to max(1, ‖g‖∞)
  /// when H = 0). Small ρ: fewer outer iterations, worse conditioned subproblems.
  double prox_regularization = 1e-6;
  /// The proximal loop stops when ρ‖x_{k+1} − x_k‖∞ ≤ tol · max(1, ‖g‖∞).
  double stationarity_tolerance = 1e-10;
  /// H is rejected as asymmetric when |H_ij − H_ji| > tol · max(1, max|H|).
  double symmetry_tolerance = 1e-9;
};

/// What a caller of DenseQpSolver::solve() promises is unchanged since the previous solve (or
/// prepareHessian()). A broken promise is not detected: the stale data is used.
enum class DenseQpReuse {
  kNothing,  ///< validate and factorise everything
  /// H unchanged: its Cholesky factor is reused, H is neither validated nor factorised (the RTI
  /// feedback phase, where H was fixed in the preparation phase).
  kHessian,
  /// H and A unchanged, only g and the bounds changed (the RTI feedback of a condensed QP).
  /// Besides the Cholesky factor, Aᵀ and the row norms are reused, A is not validated, and the
  /// active-set factor (J, R) the previous solve ended with is reused as it is instead of being
  /// rebuilt from the warm start, as long as every constraint in it is still present on the same
  /// side and the equalities are the same (otherwise, and after kMaxFactorReuses reuses in a row,
  /// the warm start is re-factorised as usual). An unchanged active set then costs O(n·(n + nc)).
  kHessianAndConstraints,
};

/// Dense convex QP solver (see the top of this header). Construct once per problem size; solve()
/// never allocates. Not thread-safe: one instance per thread.
class DenseQpSolver {
 public:
  /// Allocates every workspace. Throws std::invalid_argument (naming the field) for nv < 1,
  /// nc < 0 or a non-positive/non-finite setting.
  DenseQpSolver(int nv, int nc, DenseQpSettings s = {});

  /// Solves qp, warm-started from the active set of the last solve that ended kSolved or
  /// kIterationLimit (constraints whose side has become infinite are skipped). Never allocates.
  QpStatus solve(const DenseQp& qp) { return solve(qp, false); }

  /// As solve(qp); with hessian_unchanged = true the Cholesky factor of the previous solve (or
  /// prepareHessian()) is reused and H is neither validated nor factorised, only read for
  /// objective() (the RTI feedback phase, where H was fixed in the preparation phase). Falls
  /// back to factorising if there is no valid factor.
  QpStatus solve(const DenseQp& qp, bool hessian_unchanged) {
    return solve(qp, hessian_unchanged ? DenseQpReuse::kHessian : DenseQpReuse::kNothing);
  }

  /// As solve(qp), reusing what `reuse` promises is unchanged (see DenseQpReuse). Falls back to
  /// factorising whatever has no valid factor yet. Never allocates.
  QpStatus solve(const DenseQp& qp, DenseQpReuse reuse);

  /// Consecutive solves whose active-set factor was carried over by kHessianAndConstraints
  /// before it is rebuilt from L⁻ᵀ: each solve's Givens updates add rounding to J and R, so an
  /// unbounded chain could drift (the RTI refactorises every preparation, a chain of 1).
  static constexpr int kMaxFactorReuses = 50;

  /// The last solve started from the carried-over active-set factor (kHessianAndConstraints).
  bool factorReused() const { return factor_reused_; }

  /// The RTI preparation phase: validates and factorises qp.H only, so that the following
  /// solve(qp, true) in the feedback phase does no O(n³) work. False if H is unusable (wrong
  /// size, non-finite, asymmetric, indefinite; message() says which); the solution and the warm
  /// start are untouched either way. Never allocates.
  bool prepareHessian(const DenseQp& qp);

  /// Forgets the active set and the proximal centre: the next solve is a cold start.
  void resetWarmStart();

  /// Primal solution of the last solve (kIterationLimit/kInfeasible: the last dual iterate;
  /// kInvalidInput leaves it as it was). kIterationLimit is also returned, early and with a
  /// message() saying so, when H is singular and the objective is unbounded below on the
  /// feasible set (there is no solution to return).
  const Eigen::VectorXd& x() const { return x_; }
  /// Bound multipliers (nv), sign convention at the top of this header.
  const Eigen::VectorXd& yBounds() const { return y_bounds_; }
  /// Row multipliers (nc), sign convention at the top of this header.
  const Eigen::VectorXd& yConstraints() const { return y_constraints_; }
  /// ½xᵀHx + gᵀx at x().
  double objective() const { return objective_; }
  /// Active-set changes in the last solve: constraints added plus constraints dropped, including
  /// the warm-start constraints dropped for a negative multiplier before the dual iterations.
  /// Re-factorising the warm start is not counted, so a warm start whose active set is still
  /// optimal reports 0 (then the solve was one equality-constrained solve and one feasibility
  /// scan).
  int iterations() const { return iterations_; }
  /// Proximal-point outer iterations in the last solve (1 when H was positive definite).
  int proxIterations() const { return prox_iterations_; }
  /// The proximal weight ρ of the current Hessian factor (0: H used as is).
  double regularization() const { return rho_; }
  /// Number of constraints in the final active set.
  int activeSetSize() const { return factor_.size(); }
  /// Outcome of the last solve().
  QpStatus status() const { return status_; }
  /// Human-readable detail of the last status (which field was invalid, which constraint was
  /// found infeasible). Never allocates.
  const char* message() const { return message_.data(); }

  /// KKT residuals of the returned point for qp (all infinity norms).
  struct Kkt {
    double stationarity;     ///< ‖Hx + g + yBounds + Aᵀ yConstraints‖∞
    double primal;           ///< largest bound or row violation
    double complementarity;  ///< max |y_i|·(distance to the side y_i's sign selects); |y_i| if that side is infinite
  };
  /// Residuals of (x(), yBounds(), yConstraints()) for qp. Never allocates.
  Kkt kkt(const DenseQp& qp) const;

 private:
  enum class Side : int { kNone = 0, kLower = 1, kUpper = 2, kEquality = 3 };

  bool validateSizes(const DenseQp& qp);
  bool validateHessian(const DenseQp& qp);
  bool validate(const DenseQp& qp, bool check_hessian, bool check_constraints);
  /// The active set the last solve ended with is still usable for qp: every member present on
  /// its side, the same equalities (dependent equalities skipped in that solve count as changed).
  bool activeSetStillValid(const DenseQp& qp) const;
  /// Cholesky of H + ρI into L_, and J0_ = L⁻ᵀ. False (message_ set) if H is not PSD.
  bool factorise(const DenseQp& qp);
  bool choleskyInPlace(double rho, double min_pivot);
  void prepareConstraints(const DenseQp& qp);
  /// Builds the factor from the equalities and the stored warm-start set.
  void initialiseActiveSet(const DenseQp& qp);
  /// One strictly convex subproblem with linear term lin_, from the current active set.
  QpStatus solveSubproblem(const DenseQp& qp);
  QpStatus dualIterations(const DenseQp& qp);
  /// The proximal-point outer loop around solveSubproblem (H singular).
  QpStatus proximalIterations(const DenseQp& qp);
  /// Largest t ≥ 0 keeping x_ + t·dir feasible for the inactive constraints (inf if unlimited).
  double rayLength(const DenseQp& qp, const Eigen::VectorXd& dir);
  /// x_, u_ from the current active set; then drop negative inequality multipliers.
  void equalitySolutionAndDrop();
  /// Most violated inactive constraint (index, side); false if none.
  bool mostViolated(const DenseQp& qp, int& index, Side& side);
  void normalImage(int index, Side side, Eigen::VectorXd& d) const;
  double slack(const DenseQp& qp, int index, Side side) const;
  double rhs(const DenseQp& qp, int index, Side side) const;
  void dropActive(int pos, Eigen::VectorXd* d);
  void finish(const DenseQp& qp, QpStatus s);

  int nv_;
  int nc_;
  DenseQpSettings settings_;

  // Hessian factor: L_ L_ᵀ = H + ρI, J0_ = L_⁻ᵀ.
  Eigen::MatrixXd L_;
  Eigen::MatrixXd J0_;
  double rho_ = 0.0;
  bool factor_valid_ = false;
  int coupled_ = 0;  // leading block of H that couples variables; the rest of H is diagonal

  bool constraints_prepared_ = false;  // At_ and row_norm_ hold the A of an earlier solve
  // factor_ and active_* are the final active set of the last kSolved/kIterationLimit solve,
  // built on the current Hessian factor.
  bool active_factor_current_ = false;
  bool factor_reused_ = false;
  int factor_reuses_ = 0;  // consecutive solves that carried the active-set factor over

  detail::ActiveSetFactor factor_;
  Eigen::VectorXi active_index_;  // constraint index at each active position (bounds first: < nv)
  Eigen::VectorXi active_side_;   // Side at each active position
  Eigen::VectorXd active_rhs_;    // b_j of n_jᵀx ≥ b_j
  Eigen::VectorXd u_;             // multipliers u_j ≥ 0 (equalities: free) of n_jᵀx ≥ b_j
  Eigen::VectorXi state_;         // Side per constraint (nv + nc)

  Eigen::VectorXi warm_index_;
  Eigen::VectorXi warm_side_;
  int warm_count_ = 0;
  bool have_prox_centre_ = false;

  // Per-solve data and work vectors.
  Eigen::MatrixXd At_;        // Aᵀ: rows of A as contiguous columns
  Eigen::VectorXd row_norm_;  // ‖A_i‖
  Eigen::VectorXd Ax_;
  Eigen::VectorXd lin_;       // linear term of the current subproblem
  Eigen::VectorXd x_prox_;
  Eigen::VectorXd prox_step_;  // x_{k+1} − x_k of the last proximal iteration
  Eigen::VectorXd d_, z_, r_, work_;

  Eigen::VectorXd x_;
  Eigen::VectorXd y_bounds_;
  Eigen::VectorXd y_constraints_;
  double objective_ = 0.0;
  int iterations_ = 0;
  int prox_iterations_ = 0;
  QpStatus status_ = QpStatus::kInvalidInput;
  std::array<char, 160> message_{};
};

}  // namespace so3nmpc::qp
