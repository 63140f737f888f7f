#include "so3nmpc/qp/riccati_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "ocp_qp_common.hpp"
#include "riccati_workspace.hpp"

namespace so3nmpc::qp {

struct RiccatiSolver::Workspace {
  explicit Workspace(const OcpQpDims& dims) : newton(dims), finish(dims) {}
  detail::RiccatiNewton newton;
  detail::FinishWork finish;
  const OcpQp* qp = nullptr;
  detail::DataCheck data = detail::DataCheck::kInvalid;
  bool has_previous = false;  ///< the iterate holds a solution usable as warm start
  double gradient_scale = 1.0;  ///< max(1, |q|, |r|, l1): scale of the dual residuals
};

namespace {

void checkSettings(const RiccatiSettings& s) {
  auto fail = [](const char* field, double v) {
    throw std::invalid_argument(std::string("RiccatiSettings.") + field + " is invalid: " +
                                std::to_string(v));
  };
  if (s.max_iterations < 1) fail("max_iterations", s.max_iterations);
  if (!(s.tol_stationarity > 0.0)) fail("tol_stationarity", s.tol_stationarity);
  if (!(s.tol_feasibility > 0.0)) fail("tol_feasibility", s.tol_feasibility);
  if (!(s.tol_complementarity > 0.0)) fail("tol_complementarity", s.tol_complementarity);
  if (!(s.init_slack > 0.0)) fail("init_slack", s.init_slack);
  if (!(s.init_mu > 0.0)) fail("init_mu", s.init_mu);
  if (!(s.step_fraction > 0.0 && s.step_fraction < 1.0)) fail("step_fraction", s.step_fraction);
  if (!(s.warm_start_floor > 0.0)) fail("warm_start_floor", s.warm_start_floor);
  if (!(s.slack_tolerance >= 0.0)) fail("slack_tolerance", s.slack_tolerance);
  if (!(s.divergence_multiplier > 0.0)) fail("divergence_multiplier", s.divergence_multiplier);
  if (!(s.precision_floor_factor >= 1.0)) fail("precision_floor_factor", s.precision_floor_factor);
}

/// Which inequalities exist for this data: finite bounds, slacks only on soft rows.
void setMasks(const OcpQp& qp, detail::RiccatiNewton* nt) {
  for (int k = 0; k <= qp.dims.N; ++k) {
    detail::RiccatiStage& s = nt->stages[k];
    for (int i = 0; i < s.nu; ++i) {
      s.mask(i) = std::isfinite(qp.lbu[k](i)) ? 1.0 : 0.0;
      s.mask(s.oUb() + i) = std::isfinite(qp.ubu[k](i)) ? 1.0 : 0.0;
    }
    for (int j = 0; j < s.ng; ++j) {
      const bool soft = isSoftRow(qp.l1[k](j));
      const bool lo = std::isfinite(qp.lg[k](j)), hi = std::isfinite(qp.ug[k](j));
      s.soft(j) = soft ? 1.0 : 0.0;
      s.mask(s.oL() + j) = lo ? 1.0 : 0.0;
      s.mask(s.oU() + j) = hi ? 1.0 : 0.0;
      s.mask(s.oSl() + j) = lo && soft ? 1.0 : 0.0;
      s.mask(s.oSu() + j) = hi && soft ? 1.0 : 0.0;
    }
  }
}

/// Starting point: primal from the previous solution (warm) or from mid-bound inputs (cold),
/// states simulated from x0 so the dynamics hold, slacks and multipliers off the boundary.
void initialise(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, bool warm,
                const RiccatiSettings& set, detail::RiccatiNewton* nt) {
  const int N = qp.dims.N;
  const double floor = warm ? set.warm_start_floor : set.init_slack;
  for (int k = 0; k <= N; ++k) {
    detail::RiccatiStage& s = nt->stages[k];
    if (!warm) {
      for (int i = 0; i < s.nu; ++i) {
        const double lo = qp.lbu[k](i), hi = qp.ubu[k](i);
        s.u(i) = std::isfinite(lo) && std::isfinite(hi) ? 0.5 * (lo + hi) : std::clamp(0.0, lo, hi);
      }
      if (s.nu > 0) s.pi.setZero();
    }
    if (k == 0) {
      s.x = x0;
    } else {
      const detail::RiccatiStage& prev = nt->stages[k - 1];
      s.x = qp.b[k - 1];
      s.x.noalias() += qp.A[k - 1] * prev.x;
      s.x.noalias() += qp.B[k - 1] * prev.u;
    }
    s.g.noalias() = qp.C[k] * s.x;
    if (s.nu > 0) s.g.noalias() += qp.D[k] * s.u;
    // Slack variables of soft rows first: the row inequalities depend on them. Cold, a slack
    // absorbs the row's current violation, so the relaxed rows start primal feasible.
    for (int j = 0; j < s.ng; ++j) {
      const int iSl = s.oSl() + j, iSu = s.oSu() + j;
      if (warm) {
        s.t(iSl) = s.mask(iSl) > 0.0 ? std::max(s.t(iSl), floor) : 1.0;
        s.t(iSu) = s.mask(iSu) > 0.0 ? std::max(s.t(iSu), floor) : 1.0;
      } else {
        s.t(iSl) = s.mask(iSl) > 0.0 ? floor + std::max(0.0, qp.lg[k](j) - s.g(j)) : 1.0;
        s.t(iSu) = s.mask(iSu) > 0.0 ? floor + std::max(0.0, s.g(j) - qp.ug[k](j)) : 1.0;
      }
    }
    for (int i = 0; i < s.oSl(); ++i) {
      if (s.mask(i) <= 0.0) continue;
      double c;
      if (i < s.oUb()) {
        c = s.u(i) - qp.lbu[k](i);
      } else if (i < s.oL()) {
        c = qp.ubu[k](i - s.oUb()) - s.u(i - s.oUb());
      } else if (i < s.oU()) {
        const int j = i - s.oL();
        c = s.g(j) - qp.lg[k](j) + (s.mask(s.oSl() + j) > 0.0 ? s.t(s.oSl() + j) : 0.0);
      } else {
        const int j = i - s.oU();
        c = qp.ug[k](j) - s.g(j) + (s.mask(s.oSu() + j) > 0.0 ? s.t(s.oSu() + j) : 0.0);
      }
      s.t(i) = std::max(c, floor);
    }
    for (int i = 0; i < s.m; ++i) {
      if (s.mask(i) <= 0.0) {
        s.t(i) = 1.0;
        s.lam(i) = 0.0;
      } else {
        s.lam(i) = warm ? std::max(s.lam(i), floor) : set.init_mu / s.t(i);
      }
    }
    if (!warm) {
      // Soft sides: split the marginal penalty l1 + l2 s between the row and its slack, which
      // zeroes the slack's dual residual (its optimal multipliers are of that size, often far
      // from init_mu, and growing them through the barrier costs many short steps).
      for (int j = 0; j < s.ng; ++j) {
        for (const auto& [iRow, iS] : {std::pair{s.oL() + j, s.oSl() + j}, {s.oU() + j, s.oSu() + j}}) {
          if (s.mask(iS) <= 0.0) continue;
          const double half = 0.5 * (qp.l1[k](j) + qp.l2[k](j) * s.t(iS));
          s.lam(iRow) = std::max(s.lam(iRow), half);
          s.lam(iS) = std::max(s.lam(iS), half);
        }
      }
    }
  }
}

void takeStep(double alpha, detail::RiccatiNewton* nt) {
  for (detail::RiccatiStage& s : nt->stages) {
    s.u += alpha * s.du;
    s.x += alpha * s.dx;  // dx_0 = 0 keeps x_0 = x0
    s.pi += alpha * s.dpi;
    s.t += alpha * s.dt;
    s.lam += alpha * s.dlam;
  }
}

}  // namespace

RiccatiSolver::RiccatiSolver(const OcpQpDims& dims, const RiccatiSettings& settings)
    : dims_(dims), settings_(settings) {
  dims_.validate();
  checkSettings(settings_);
  ws_ = std::make_unique<Workspace>(dims_);
}

RiccatiSolver::~RiccatiSolver() = default;

void RiccatiSolver::prepare(const OcpQp& qp) {
  detail::checkLayout(qp, dims_);
  ws_->qp = &qp;
  ws_->data = detail::checkData(qp);
  if (ws_->data != detail::DataCheck::kOk) return;
  double scale = 1.0;
  for (int k = 0; k <= dims_.N; ++k) {
    scale = std::max(scale, qp.q[k].lpNorm<Eigen::Infinity>());
    if (k < dims_.N) scale = std::max(scale, qp.r[k].lpNorm<Eigen::Infinity>());
    if (qp.dims.ng[k] > 0) scale = std::max(scale, qp.l1[k].maxCoeff());
  }
  ws_->gradient_scale = scale;
}

void RiccatiSolver::resetWarmStart() { ws_->has_previous = false; }

QpStatus RiccatiSolver::solve(const Eigen::Ref<const Eigen::VectorXd>& x0, OcpQpSolution* sol) {
  Workspace& ws = *ws_;
  if (sol == nullptr || !detail::hasLayout(*sol, dims_)) return QpStatus::kInvalidInput;
  sol->iterations = 0;
  if (ws.qp == nullptr || x0.size() != dims_.nx || !x0.allFinite() ||
      ws.data == detail::DataCheck::kInvalid) {
    return sol->status = QpStatus::kInvalidInput;
  }
  if (ws.data == detail::DataCheck::kInfeasible) return sol->status = QpStatus::kInfeasible;
  const OcpQp& qp = *ws.qp;
  detail::RiccatiNewton& nt = ws.newton;

  setMasks(qp, &nt);
  initialise(qp, x0, settings_.warm_start && ws.has_previous, settings_, &nt);

  QpStatus status = QpStatus::kIterationLimit;
  int it = 0;
  for (;; ++it) {
    const detail::RiccatiNewton::Measures m = nt.evaluate(qp);
    if (!m.finite || m.max_lam > settings_.divergence_multiplier) {
      // Diverging multipliers: the hard constraints admit no point. Hand back the (finite,
      // bound-respecting) cold starting point rather than a blown-up iterate.
      initialise(qp, x0, false, settings_, &nt);
      status = QpStatus::kInfeasible;
      break;
    }
    // The stationarity tolerance scales with the multipliers: its rounding floor grows with them.
    const double dual_scale = std::max(ws.gradient_scale, m.max_lam);
    auto converged = [&](double factor) {
      return m.stationarity <= factor * settings_.tol_stationarity * dual_scale &&
             m.feasibility <= factor * settings_.tol_feasibility &&
             m.max_comp <= factor * settings_.tol_complementarity;
    };
    if (converged(1.0)) {
      status = QpStatus::kSolved;
      break;
    }
    if (it == settings_.max_iterations) break;
    if (!nt.factorize(qp)) {
      // At the start: R_k + B'P B not positive definite, i.e. R is not PD (bad data). Later:
      // barrier weights near 1e16 have exhausted double precision; the iterate is the best there
      // is and counts as solved within precision_floor_factor times the tolerances.
      if (it == 0) {
        status = QpStatus::kInvalidInput;
      } else {
        status = converged(settings_.precision_floor_factor) ? QpStatus::kSolved
                                                            : QpStatus::kIterationLimit;
      }
      break;
    }

    // Predictor: pure Newton (affine-scaling) direction.
    for (detail::RiccatiStage& s : nt.stages) s.rc = s.t.cwiseProduct(s.lam);
    nt.solve(qp);
    const double alpha_aff = std::min(1.0, nt.maxStep());
    double mu_aff = 0.0;
    for (detail::RiccatiStage& s : nt.stages) {
      mu_aff += (s.t + alpha_aff * s.dt).cwiseProduct(s.lam + alpha_aff * s.dlam).dot(s.mask);
      s.dt_aff = s.dt;
      s.dlam_aff = s.dlam;
    }
    mu_aff = m.n_active > 0 ? mu_aff / m.n_active : 0.0;

    // Corrector: centring by Mehrotra's heuristic plus the second-order term.
    const double ratio = m.mu > 0.0 ? mu_aff / m.mu : 0.0;
    const double target = ratio * ratio * ratio * m.mu;
    for (detail::RiccatiStage& s : nt.stages) {
      s.rc = (s.t.cwiseProduct(s.lam) + s.dt_aff.cwiseProduct(s.dlam_aff)).array() - target;
      s.rc = s.rc.cwiseProduct(s.mask);
    }
    nt.solve(qp);
    const double alpha = std::min(1.0, settings_.step_fraction * nt.maxStep());
    takeStep(alpha, &nt);
  }

  sol->iterations = it;
  sol->status = status;
  if (status == QpStatus::kInvalidInput) {
    ws.has_previous = false;
    return status;
  }
  for (int k = 0; k <= dims_.N; ++k) {
    const detail::RiccatiStage& s = nt.stages[k];
    if (k < dims_.N) {
      // Interior iterates meet the bounds only to the tolerance; the returned input meets them.
      sol->u[k] = s.u.cwiseMax(qp.lbu[k]).cwiseMin(qp.ubu[k]);
      sol->pi[k] = s.pi;
      sol->lam_u[k] = s.lam.head(s.nu) - s.lam.segment(s.oUb(), s.nu);
    }
    sol->lam_g[k] = s.lam.segment(s.oL(), s.ng) - s.lam.segment(s.oU(), s.ng);
  }
  sol->x[0] = x0;
  detail::simulateStates(qp, sol);
  detail::finishSolution(qp, settings_.slack_tolerance, &ws.finish, sol);
  ws.has_previous = status == QpStatus::kSolved;
  return status;
}

}  // namespace so3nmpc::qp
