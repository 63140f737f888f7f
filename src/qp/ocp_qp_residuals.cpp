#include "so3nmpc/qp/ocp_qp_residuals.hpp"

#include <algorithm>
#include <cmath>

namespace so3nmpc::qp {

namespace {

/// Multiplier times distance for one side of a bound; an absent (infinite) bound must carry no
/// multiplier, which is reported as dual infeasibility instead.
void sideResidual(double multiplier, double bound, double distance, double* comp, double* dual) {
  if (multiplier <= 0.0) return;
  if (!std::isfinite(bound)) {
    *dual = std::max(*dual, multiplier);
    return;
  }
  *comp = std::max(*comp, multiplier * std::abs(distance));
}

}  // namespace

double OcpQpResiduals::max() const {
  return std::max({dynamics, stationarity, input_bounds, hard_rows, slack_mismatch,
                   dual_feasibility, complementarity});
}

double objectiveValue(const OcpQp& qp, const OcpQpSolution& sol) {
  const int N = qp.dims.N;
  double f = 0.0;
  for (int k = 0; k <= N; ++k) {
    const Eigen::VectorXd& x = sol.x[k];
    f += 0.5 * x.dot(qp.Q[k] * x) + qp.q[k].dot(x);
    if (k < N) {
      const Eigen::VectorXd& u = sol.u[k];
      f += u.dot(qp.S[k] * x) + 0.5 * u.dot(qp.R[k] * u) + qp.r[k].dot(u);
    }
    for (int j = 0; j < qp.dims.ng[k]; ++j) {
      if (!isSoftRow(qp.l1[k](j))) continue;
      const double s = sol.slack[k](j);
      f += qp.l1[k](j) * s + 0.5 * qp.l2[k](j) * s * s;
    }
  }
  return f;
}

OcpQpResiduals computeResiduals(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0,
                                const OcpQpSolution& sol) {
  const int N = qp.dims.N;
  OcpQpResiduals res;
  res.dynamics = (sol.x[0] - x0).lpNorm<Eigen::Infinity>();
  for (int k = 0; k < N; ++k) {
    const Eigen::VectorXd defect =
        qp.A[k] * sol.x[k] + qp.B[k] * sol.u[k] + qp.b[k] - sol.x[k + 1];
    res.dynamics = std::max(res.dynamics, defect.lpNorm<Eigen::Infinity>());
  }

  for (int k = 0; k <= N; ++k) {
    const Eigen::VectorXd& x = sol.x[k];
    Eigen::VectorXd g = qp.C[k] * x;
    if (k < N) g += qp.D[k] * sol.u[k];

    // Stationarity in x_k (x_0 is fixed, so it has none) and in u_k.
    if (k >= 1) {
      Eigen::VectorXd rx = qp.Q[k] * x + qp.q[k] - sol.pi[k - 1] - qp.C[k].transpose() * sol.lam_g[k];
      if (k < N) rx += qp.S[k].transpose() * sol.u[k] + qp.A[k].transpose() * sol.pi[k];
      res.stationarity = std::max(res.stationarity, rx.lpNorm<Eigen::Infinity>());
    }
    if (k < N) {
      const Eigen::VectorXd& u = sol.u[k];
      const Eigen::VectorXd ru = qp.R[k] * u + qp.S[k] * x + qp.r[k] + qp.B[k].transpose() * sol.pi[k] -
                                 sol.lam_u[k] - qp.D[k].transpose() * sol.lam_g[k];
      res.stationarity = std::max(res.stationarity, ru.lpNorm<Eigen::Infinity>());
      for (int i = 0; i < qp.dims.nu; ++i) {
        const double lo = qp.lbu[k](i), hi = qp.ubu[k](i), lam = sol.lam_u[k](i);
        res.input_bounds = std::max(res.input_bounds, boundViolation(lo, u(i), hi));
        sideResidual(lam, lo, u(i) - lo, &res.complementarity, &res.dual_feasibility);
        sideResidual(-lam, hi, hi - u(i), &res.complementarity, &res.dual_feasibility);
      }
    }

    for (int j = 0; j < qp.dims.ng[k]; ++j) {
      const double lo = qp.lg[k](j), hi = qp.ug[k](j), lam = sol.lam_g[k](j);
      const double violation = boundViolation(lo, g(j), hi);
      const double s = sol.slack[k](j);
      res.slack_mismatch = std::max(res.slack_mismatch, std::abs(s - violation));
      const bool soft = isSoftRow(qp.l1[k](j));
      const double s_used = soft ? s : 0.0;
      if (soft) {
        // The row multiplier is capped by the marginal penalty, and reaches it when relaxed.
        const double cap = qp.l1[k](j) + qp.l2[k](j) * s;
        res.dual_feasibility = std::max(res.dual_feasibility, std::abs(lam) - cap);
        res.complementarity = std::max(res.complementarity, s * (cap - std::abs(lam)));
      } else {
        res.hard_rows = std::max(res.hard_rows, violation);
      }
      sideResidual(lam, lo, g(j) + s_used - lo, &res.complementarity, &res.dual_feasibility);
      sideResidual(-lam, hi, hi - g(j) + s_used, &res.complementarity, &res.dual_feasibility);
    }
  }
  return res;
}

}  // namespace so3nmpc::qp
