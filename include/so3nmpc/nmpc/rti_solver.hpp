#pragma once
// Direct multiple shooting with Gauss-Newton SQP in the real-time-iteration scheme (Diehl et
// al.): the iterate (x_0..x_N, u_0..u_{N-1}) of the AttitudeOcp is improved by one QP per
// control step, split into
//   prepare():   shift the previous solution, integrate every interval with its sensitivities,
//                evaluate residuals and constraints, build the QP in the changes
//                (Delta x_k in the OCP's StateSpace, Delta u_k) and let the QP solver do all
//                x0-independent work;
//   feedback(x): check the measured state, Delta x_0 = diff(x_0, x_hat), solve the QP, update
//                the iterate (x_k <- x_k (+) Delta x_k, u_k <- u_k + Delta u_k), return u_0.
// The Gauss-Newton QP of node k: with r(x_k (+) dx, u_k + du) ~= r + J_x T dx + J_u du,
//   Q = 2 (J_x T)^T (J_x T),  S = 2 J_u^T J_x T,  R = 2 J_u^T J_u,  q = 2 (J_x T)^T r, ...
// dynamics  dx_{k+1} = J1 (A T dx_k + B du_k) + diff(x_{k+1}, Phi(x_k, u_k)),
// where T = d integrate / d dx at x_k and J1 = d diff(x_{k+1}, .) / d . at Phi(x_k, u_k):
// the solver only talks to the state through StateSpace, so a new state space changes nothing
// here. Everything is allocated in the constructor; prepare() and feedback() never allocate.
#include <chrono>
#include <memory>
#include <vector>

#include "so3nmpc/core/types.hpp"
#include "so3nmpc/nmpc/rti_settings.hpp"
#include "so3nmpc/ocp/attitude_ocp.hpp"
#include "so3nmpc/qp/ocp_qp.hpp"
#include "so3nmpc/qp/ocp_qp_solver.hpp"

namespace so3nmpc::nmpc {

class RtiSolver {
 public:
  /// Keeps a pointer to `ocp`, which must outlive the solver. Sizes every workspace. Throws
  /// std::invalid_argument naming the bad field of `s` (or the unknown QP solver name).
  RtiSolver(const ocp::AttitudeOcp& ocp, const RtiSettings& s);
  /// As above with a caller-made QP solver (settings.qp_solver is ignored). It must have been
  /// built for qpDims(ocp); throws std::invalid_argument if it is null.
  RtiSolver(const ocp::AttitudeOcp& ocp, const RtiSettings& s,
            std::unique_ptr<qp::OcpQpSolver> qp_solver);
  RtiSolver(const ocp::AttitudeOcp&& ocp, const RtiSettings& s) = delete;

  /// Layout of the QP this solver builds for `ocp`: nx = ndx, nu = rotors, ng = constraint rows.
  static qp::OcpQpDims qpDims(const ocp::AttitudeOcp& ocp);
  ~RtiSolver();
  RtiSolver(const RtiSolver&) = delete;
  RtiSolver& operator=(const RtiSolver&) = delete;

  const ocp::AttitudeOcp& ocp() const { return *ocp_; }
  const RtiSettings& settings() const { return settings_; }
  int N() const { return N_; }

  /// Parameters of node k = 0..N, used from the next prepare() on. Returns false (and keeps the
  /// old ones) when p is not usable (ocp().isUsable) or k is out of range. Allocation-free.
  bool setNodeParams(int k, const ocp::NodeParams& p);
  const ocp::NodeParams& nodeParams(int k) const { return params_[static_cast<std::size_t>(k)]; }

  /// Iterate := the open-loop simulation from x with each node's U_ss (clipped to its bounds).
  /// Returns false when x is not a finite state with R on SO(3). Allocation-free.
  bool initialize(const Vec12& x);
  /// As above with the given thrusts at every node.
  bool initialize(const Vec12& x, const RotorVec& u);
  bool initialized() const { return initialized_; }

  /// Preparation phase (see the top). Shifts only if a feedback() happened since the last
  /// prepare(). Returns false if the linearisation was not finite (the next feedback() then
  /// sends the fallback command). Requires initialize().
  bool prepare();

  /// Feedback phase for the measured state x_hat. Writes the thrusts to apply to *u0 (always
  /// finite and inside node 0's bounds) and returns what happened.
  const RtiResult& feedback(const Vec12& x_hat, RotorVec* u0);

  /// Intervals the next prepare() shifts by (clamped to [0, N]); allocation-free.
  void setShiftIntervals(int m);

  /// Forgets the QP warm start.
  void resetWarmStart();
  /// Forgets the iterate, the last good command and the warm start: the next feedback()
  /// initializes from its measurement.
  void reset();

  const RtiResult& lastResult() const { return result_; }
  /// The iterate: states x_0..x_N and thrusts u_0..u_{N-1}.
  const std::vector<Vec12>& states() const { return x_; }
  const std::vector<RotorVec>& controls() const { return u_; }
  /// The QP of the last linearisation and its last solution (diagnostics and tests).
  const qp::OcpQp& qp() const { return qp_; }
  const qp::OcpQpSolution& qpSolution() const { return sol_; }
  const qp::OcpQpSolver& qpSolver() const { return *qp_solver_; }
  /// Cost of the current iterate: sum of node costs plus penalties (allocation-free).
  double objective() const;
  /// Largest dynamics defect |diff(x_{k+1}, Phi(x_k, u_k))|_inf of the current iterate.
  double maxDefect() const;

 private:
  void shift(int m);
  bool linearize();
  bool checkState(const Vec12& x_hat, Vec12* x_used, bool* projected) const;
  void safeCommand(RotorVec* u0) const;
  double applyStep();
  void clipToBounds(RotorVec* u, const ocp::NodeParams& p, bool* clipped) const;

  using Clock = std::chrono::steady_clock;

  const ocp::AttitudeOcp* ocp_;
  const ocp::StateSpace* space_;
  RtiSettings settings_;
  int N_, nu_, ndx_;
  std::vector<ocp::NodeParams> params_;
  std::vector<Vec12> x_;
  std::vector<RotorVec> u_;
  qp::OcpQpDims dims_;
  qp::OcpQp qp_;
  qp::OcpQpSolution sol_;
  std::unique_ptr<qp::OcpQpSolver> qp_solver_;
  RtiResult result_;
  RotorVec last_good_u0_;
  bool have_good_u0_ = false;
  bool initialized_ = false;
  bool prepared_ = false;
  bool needs_shift_ = false;
  double last_prepare_s_ = 0.0;
  double cost_at_linearization_ = 0.0;
  Vec12 last_good_x_hat_ = Vec12::Zero();
  ocp::TangentVec dx0_;
};

}  // namespace so3nmpc::nmpc
