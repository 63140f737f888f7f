#pragma once
// Typed settings of the real-time-iteration solver and the per-step result it reports.
#include <string>

#include "so3nmpc/core/status.hpp"
#include "so3nmpc/qp/dense_qp.hpp"

namespace so3nmpc::nmpc {

struct RtiSettings {
  /// Gauss-Newton (SQP) iterations per feedback() call (the paper, and RTI: 1).
  int iterations_per_step = 1;
  /// Iterate until the step is below step_tolerance (or max_iterations); overrides
  /// iterations_per_step. Used to compare with an NLP solver, not for real-time control.
  bool run_to_convergence = false;
  /// Cap on the iterations of the run-to-convergence mode.
  int max_iterations = 100;
  /// Convergence: infinity norm of the full step (all Delta x_k, Delta u_k) below this.
  double step_tolerance = 1e-9;
  /// "condensing" (dense active set, warm-started) or "riccati" (interior point).
  std::string qp_solver = "condensing";
  /// Wall-clock budget of one feedback() call [s]; 0 = none. Another SQP iteration is only
  /// started if the last one would still fit; the last completed iterate is returned.
  double feedback_budget_s = 0.0;
  /// A measured attitude whose largest |R^T R - I| entry is below this is used as is...
  double orthonormality_tolerance = 1e-9;
  /// ... below this it is projected onto SO(3) (and the result says so); above, rejected.
  double projection_tolerance = 1e-2;
  /// A measured body rate above this multiple of omega_max is rejected as a sensor fault.
  double rate_sanity_factor = 10.0;
  /// A soft row counts as relaxed when its slack exceeds this.
  double relaxed_tolerance = 1e-6;
  /// The command is reported as clipped when clipping moved a thrust by more than this [N].
  double clip_tolerance = 1e-6;
  /// Intervals the previous solution is shifted by in prepare() (controller period / interval).
  int shift_intervals = 1;
};

/// Empty if `s` is usable, otherwise a message naming the bad field and its value (the QP
/// solver name is checked when the solver is built).
std::string validate(const RtiSettings& s);

/// What one RTI step did.
struct RtiResult {
  ControlStatus status = ControlStatus::kOk;
  qp::QpStatus qp_status = qp::QpStatus::kSolved;  ///< status of the last QP solved
  bool projected = false;        ///< the measured attitude was projected onto SO(3)
  bool clipped = false;          ///< the returned thrusts had to be clipped into their bounds
  int sqp_iterations = 0;        ///< Gauss-Newton iterations completed in this feedback
  /// QP solver iterations, summed over the SQP iterations: for "condensing" the active-set
  /// changes (added plus dropped constraints) of the preparation-phase presolve and the feedback
  /// solve, for "riccati" the interior-point iterations.
  int qp_iterations = 0;
  double objective = 0.0;        ///< Gauss-Newton model of the cost at the returned iterate
  double max_slack = 0.0;        ///< largest soft-constraint relaxation in the last QP
  int relaxed_rows = 0;          ///< soft rows relaxed in the last QP
  double step_norm = 0.0;        ///< infinity norm of the last step
  double prepare_time_s = 0.0;   ///< duration of the prepare() that set up this feedback
  double feedback_time_s = 0.0;  ///< duration of this feedback()
};

}  // namespace so3nmpc::nmpc
