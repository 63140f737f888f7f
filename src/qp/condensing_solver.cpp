#include "so3nmpc/qp/condensing_solver.hpp"

#include <algorithm>

#include "condensing_workspace.hpp"
#include "ocp_qp_common.hpp"

namespace so3nmpc::qp {

struct CondensingSolver::Workspace {
  Workspace(const OcpQpDims& dims, const CondensingSettings& s)
      : condenser(dims),
        dense(condenser.nU + condenser.ns, 2 * condenser.ns),
        solver(condenser.nU + condenser.ns, 2 * condenser.ns, s.dense),
        finish(dims),
        last_x0(Eigen::VectorXd::Zero(dims.nx)) {}
  detail::Condenser condenser;
  DenseQp dense;
  DenseQpSolver solver;
  detail::FinishWork finish;
  Eigen::VectorXd last_x0;  ///< x0 of the last solve: where prepare() presolves
  const OcpQp* qp = nullptr;
  detail::DataCheck data = detail::DataCheck::kInvalid;
  bool factor_current = false;  ///< the dense solver holds the Cholesky factor of the current H
  int presolve_iterations = 0;  ///< active-set changes of the presolve not yet reported
};

CondensingSolver::CondensingSolver(const OcpQpDims& dims, const CondensingSettings& settings)
    : dims_(dims), settings_(settings) {
  dims_.validate();
  if (!(settings_.slack_tolerance >= 0.0)) {
    throw std::invalid_argument("CondensingSettings.slack_tolerance must be >= 0");
  }
  ws_ = std::make_unique<Workspace>(dims_, settings_);
}

CondensingSolver::~CondensingSolver() = default;

const DenseQp& CondensingSolver::denseQp() const { return ws_->dense; }
const DenseQpSolver& CondensingSolver::denseSolver() const { return ws_->solver; }

void CondensingSolver::resetWarmStart() { ws_->solver.resetWarmStart(); }

void CondensingSolver::prepare(const OcpQp& qp) {
  Workspace& ws = *ws_;
  detail::checkLayout(qp, dims_);
  ws.qp = &qp;
  ws.factor_current = false;
  ws.presolve_iterations = 0;
  ws.data = detail::checkData(qp);
  if (ws.data != detail::DataCheck::kOk) return;
  ws.condenser.build(qp, &ws.dense);
  if (settings_.presolve_in_prepare) {
    // Factorises H inside the dense solver and moves its active set next to the coming one.
    ws.condenser.applyInitialState(qp, ws.last_x0, &ws.dense);
    ws.solver.solve(ws.dense, DenseQpReuse::kNothing);
    ws.factor_current = ws.solver.status() != QpStatus::kInvalidInput;
    ws.presolve_iterations = ws.factor_current ? ws.solver.iterations() : 0;
  }
}

QpStatus CondensingSolver::solve(const Eigen::Ref<const Eigen::VectorXd>& x0, OcpQpSolution* sol) {
  Workspace& ws = *ws_;
  if (sol == nullptr || !detail::hasLayout(*sol, dims_)) return QpStatus::kInvalidInput;
  sol->iterations = 0;
  if (ws.qp == nullptr || x0.size() != dims_.nx || !x0.allFinite() ||
      ws.data == detail::DataCheck::kInvalid) {
    return sol->status = QpStatus::kInvalidInput;
  }
  if (ws.data == detail::DataCheck::kInfeasible) return sol->status = QpStatus::kInfeasible;
  const OcpQp& qp = *ws.qp;
  const detail::Condenser& cd = ws.condenser;

  ws.condenser.applyInitialState(qp, x0, &ws.dense);
  // Between prepare() and here only g and the row bounds changed: H, A and, when the active
  // set is still valid, its factor are reused.
  const QpStatus status = ws.solver.solve(
      ws.dense, ws.factor_current ? DenseQpReuse::kHessianAndConstraints : DenseQpReuse::kNothing);
  ws.factor_current = status != QpStatus::kInvalidInput;
  ws.last_x0 = x0;
  sol->status = status;
  sol->iterations = ws.presolve_iterations + ws.solver.iterations();
  ws.presolve_iterations = 0;
  if (status == QpStatus::kInvalidInput) return status;

  // Expansion. Clamping keeps the hard input bounds exact even for an unfinished dual iterate.
  const Eigen::VectorXd& z = ws.solver.x();
  const Eigen::VectorXd& yb = ws.solver.yBounds();
  const Eigen::VectorXd& yc = ws.solver.yConstraints();
  const int N = dims_.N, nu = dims_.nu;
  for (int k = 0; k < N; ++k) {
    sol->u[k] = z.segment(k * nu, nu).cwiseMax(qp.lbu[k]).cwiseMin(qp.ubu[k]);
    sol->lam_u[k] = -yb.segment(k * nu, nu);  // dense: y <= 0 on an active lower side
  }
  for (int k = 0; k <= N; ++k) {
    const int o = cd.row0[k], m = dims_.ng[k];
    sol->lam_g[k] = -(yc.segment(o, m) + yc.segment(cd.ns + o, m));
  }
  sol->x[0] = x0;
  detail::simulateStates(qp, sol);
  // Dynamics multipliers from the adjoint of the stage Lagrangians, backwards from x_N.
  for (int k = N; k >= 1; --k) {
    Eigen::VectorXd& pk = sol->pi[k - 1];
    pk = qp.q[k];
    pk.noalias() += qp.Q[k] * sol->x[k];
    pk.noalias() -= qp.C[k].transpose() * sol->lam_g[k];
    if (k < N) {
      pk.noalias() += qp.S[k].transpose() * sol->u[k];
      pk.noalias() += qp.A[k].transpose() * sol->pi[k];
    }
  }
  detail::finishSolution(qp, settings_.slack_tolerance, &ws.finish, sol);
  return status;
}

}  // namespace so3nmpc::qp
