#include "ocp_qp_common.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "so3nmpc/qp/ocp_qp_residuals.hpp"

namespace so3nmpc::qp::detail {

namespace {

std::string where(const char* field, int k) {
  return std::string("OcpQp.") + field + "[" + std::to_string(k) + "]";
}

template <typename Vec>
void checkCount(const Vec& v, std::size_t n, const char* field) {
  if (v.size() != n) {
    throw std::invalid_argument(std::string("OcpQp.") + field + " must have " + std::to_string(n) +
                                " entries, got " + std::to_string(v.size()));
  }
}

void checkShape(const Eigen::MatrixXd& m, int rows, int cols, const char* field, int k) {
  if (m.rows() != rows || m.cols() != cols) {
    throw std::invalid_argument(where(field, k) + " must be " + std::to_string(rows) + "x" +
                                std::to_string(cols) + ", got " + std::to_string(m.rows()) + "x" +
                                std::to_string(m.cols()));
  }
}

void checkSize(const Eigen::VectorXd& v, int n, const char* field, int k) {
  if (v.size() != n) {
    throw std::invalid_argument(where(field, k) + " must have size " + std::to_string(n) +
                                ", got " + std::to_string(v.size()));
  }
}

bool finite(const Eigen::MatrixXd& m) { return m.allFinite(); }
bool finite(const Eigen::VectorXd& v) { return v.allFinite(); }

/// Bounds may be infinite on their own side only: lower < +inf, upper > -inf, neither NaN.
bool usableBounds(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
  for (Eigen::Index i = 0; i < lo.size(); ++i) {
    if (std::isnan(lo(i)) || std::isnan(hi(i))) return false;
    if (lo(i) == HUGE_VAL || hi(i) == -HUGE_VAL) return false;
  }
  return true;
}

bool nonNegativeFinite(const Eigen::VectorXd& w) {
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    if (!std::isfinite(w(i)) || w(i) < 0.0) return false;
  }
  return true;
}

}  // namespace

void checkLayout(const OcpQp& qp, const OcpQpDims& dims) {
  if (qp.dims != dims) {
    throw std::invalid_argument("OcpQp.dims differ from the solver's dims (N=" +
                                std::to_string(dims.N) + ", nx=" + std::to_string(dims.nx) +
                                ", nu=" + std::to_string(dims.nu) + ")");
  }
  const int N = dims.N, nx = dims.nx, nu = dims.nu;
  const auto n = static_cast<std::size_t>(N);
  checkCount(qp.A, n, "A");
  checkCount(qp.B, n, "B");
  checkCount(qp.b, n, "b");
  checkCount(qp.lbu, n, "lbu");
  checkCount(qp.ubu, n, "ubu");
  const std::pair<const char*, std::size_t> per_node[] = {
      {"Q", qp.Q.size()},   {"S", qp.S.size()},   {"R", qp.R.size()},   {"C", qp.C.size()},
      {"D", qp.D.size()},   {"q", qp.q.size()},   {"r", qp.r.size()},   {"lg", qp.lg.size()},
      {"ug", qp.ug.size()}, {"l1", qp.l1.size()}, {"l2", qp.l2.size()}};
  for (const auto& [field, count] : per_node) {
    if (count != n + 1) {
      throw std::invalid_argument(std::string("OcpQp.") + field + " must have " +
                                  std::to_string(n + 1) + " entries, got " + std::to_string(count));
    }
  }
  for (int k = 0; k <= N; ++k) {
    const int m = dims.ng[k];
    if (k < N) {
      checkShape(qp.A[k], nx, nx, "A", k);
      checkShape(qp.B[k], nx, nu, "B", k);
      checkSize(qp.b[k], nx, "b", k);
      checkSize(qp.lbu[k], nu, "lbu", k);
      checkSize(qp.ubu[k], nu, "ubu", k);
      checkShape(qp.S[k], nu, nx, "S", k);
      checkShape(qp.R[k], nu, nu, "R", k);
      checkSize(qp.r[k], nu, "r", k);
      checkShape(qp.D[k], m, nu, "D", k);
    }
    checkShape(qp.Q[k], nx, nx, "Q", k);
    checkSize(qp.q[k], nx, "q", k);
    checkShape(qp.C[k], m, nx, "C", k);
    checkSize(qp.lg[k], m, "lg", k);
    checkSize(qp.ug[k], m, "ug", k);
    checkSize(qp.l1[k], m, "l1", k);
    checkSize(qp.l2[k], m, "l2", k);
  }
}

bool hasLayout(const OcpQpSolution& sol, const OcpQpDims& dims) {
  const auto n = static_cast<std::size_t>(dims.N);
  if (sol.x.size() != n + 1 || sol.u.size() != n || sol.pi.size() != n || sol.lam_u.size() != n ||
      sol.slack.size() != n + 1 || sol.lam_g.size() != n + 1) {
    return false;
  }
  for (int k = 0; k <= dims.N; ++k) {
    if (sol.x[k].size() != dims.nx || sol.slack[k].size() != dims.ng[k] ||
        sol.lam_g[k].size() != dims.ng[k]) {
      return false;
    }
    if (k < dims.N && (sol.u[k].size() != dims.nu || sol.pi[k].size() != dims.nx ||
                       sol.lam_u[k].size() != dims.nu)) {
      return false;
    }
  }
  return true;
}

DataCheck checkData(const OcpQp& qp) {
  const int N = qp.dims.N;
  for (int k = 0; k <= N; ++k) {
    if (!finite(qp.Q[k]) || !finite(qp.q[k]) || !finite(qp.C[k])) return DataCheck::kInvalid;
    if (!usableBounds(qp.lg[k], qp.ug[k])) return DataCheck::kInvalid;
    if (!nonNegativeFinite(qp.l1[k]) || !nonNegativeFinite(qp.l2[k])) return DataCheck::kInvalid;
    if (k < N) {
      if (!finite(qp.A[k]) || !finite(qp.B[k]) || !finite(qp.b[k]) || !finite(qp.S[k]) ||
          !finite(qp.R[k]) || !finite(qp.r[k]) || !finite(qp.D[k])) {
        return DataCheck::kInvalid;
      }
      if (!usableBounds(qp.lbu[k], qp.ubu[k])) return DataCheck::kInvalid;
    }
  }
  // Crossing bounds: empty feasible set on hard constraints, nonsense on soft rows.
  for (int k = 0; k <= N; ++k) {
    for (int j = 0; j < qp.dims.ng[k]; ++j) {
      if (qp.lg[k](j) > qp.ug[k](j)) {
        return isSoftRow(qp.l1[k](j)) ? DataCheck::kInvalid : DataCheck::kInfeasible;
      }
    }
    if (k < N && (qp.lbu[k].array() > qp.ubu[k].array()).any()) return DataCheck::kInfeasible;
  }
  return DataCheck::kOk;
}

FinishWork::FinishWork(const OcpQpDims& dims)
    : nx(dims.nx), nu(dims.nu), ng(std::max(1, *std::max_element(dims.ng.begin(), dims.ng.end()))) {}

void simulateStates(const OcpQp& qp, OcpQpSolution* sol) {
  for (int k = 0; k < qp.dims.N; ++k) {
    sol->x[k + 1] = qp.b[k];
    sol->x[k + 1].noalias() += qp.A[k] * sol->x[k];
    sol->x[k + 1].noalias() += qp.B[k] * sol->u[k];
  }
}

void finishSolution(const OcpQp& qp, double slack_tolerance, FinishWork* work, OcpQpSolution* sol) {
  const int N = qp.dims.N;
  double f = 0.0;
  double max_slack = 0.0;
  int relaxed = 0;
  for (int k = 0; k <= N; ++k) {
    const Eigen::VectorXd& x = sol->x[k];
    work->nx.noalias() = qp.Q[k] * x;
    f += 0.5 * x.dot(work->nx) + qp.q[k].dot(x);
    if (k < N) {
      const Eigen::VectorXd& u = sol->u[k];
      work->nu.noalias() = qp.S[k] * x;
      f += u.dot(work->nu);
      work->nu.noalias() = qp.R[k] * u;
      f += 0.5 * u.dot(work->nu) + qp.r[k].dot(u);
    }
    const int m = qp.dims.ng[k];
    if (m == 0) continue;
    auto g = work->ng.head(m);
    g.noalias() = qp.C[k] * x;
    if (k < N) g.noalias() += qp.D[k] * sol->u[k];
    for (int j = 0; j < m; ++j) {
      const double s = boundViolation(qp.lg[k](j), g(j), qp.ug[k](j));
      sol->slack[k](j) = s;
      max_slack = std::max(max_slack, s);
      if (isSoftRow(qp.l1[k](j))) {
        f += qp.l1[k](j) * s + 0.5 * qp.l2[k](j) * s * s;
        if (s > slack_tolerance) ++relaxed;
      }
    }
  }
  sol->objective = f;
  sol->max_slack = max_slack;
  sol->relaxed_rows = relaxed;
}

}  // namespace so3nmpc::qp::detail
