// Input validation and KKT residuals for DenseQpSolver. Neither allocates.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "so3nmpc/qp/dense_qp_solver.hpp"

namespace so3nmpc::qp {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Index of the first non-finite entry, or -1.
template <typename Derived>
int firstNonFinite(const Eigen::DenseBase<Derived>& m, int& col) {
  for (int j = 0; j < m.cols(); ++j) {
    for (int i = 0; i < m.rows(); ++i) {
      if (!std::isfinite(m(i, j))) {
        col = j;
        return i;
      }
    }
  }
  return -1;
}
}  // namespace

bool DenseQpSolver::validateSizes(const DenseQp& qp) {
  char* msg = message_.data();
  const std::size_t len = message_.size();
  if (qp.nv() != nv_ || qp.nc() != nc_) {
    std::snprintf(msg, len, "QP is %dx%d but the solver was built for nv = %d, nc = %d", qp.nv(),
                  qp.nc(), nv_, nc_);
    return false;
  }
  if (qp.H.rows() != nv_ || qp.H.cols() != nv_ || qp.g.size() != nv_ || qp.A.rows() != nc_ ||
      qp.A.cols() != nv_ || qp.lb.size() != nv_ || qp.ub.size() != nv_ || qp.lbA.size() != nc_ ||
      qp.ubA.size() != nc_) {
    std::snprintf(msg, len, "a member of the QP was resized (H, g, A, lb, ub, lbA or ubA)");
    return false;
  }
  return true;
}

bool DenseQpSolver::validateHessian(const DenseQp& qp) {
  char* msg = message_.data();
  const std::size_t len = message_.size();
  int col = 0;
  int row = 0;
  if ((row = firstNonFinite(qp.H, col)) >= 0) {
    std::snprintf(msg, len, "H(%d,%d) = %g is not finite", row, col, qp.H(row, col));
    return false;
  }
  const double scale = std::max(1.0, qp.H.cwiseAbs().maxCoeff());
  for (int j = 0; j < nv_; ++j) {
    for (int i = j + 1; i < nv_; ++i) {
      if (std::abs(qp.H(i, j) - qp.H(j, i)) > settings_.symmetry_tolerance * scale) {
        std::snprintf(msg, len, "H is not symmetric: H(%d,%d) = %g but H(%d,%d) = %g", i, j,
                      qp.H(i, j), j, i, qp.H(j, i));
        return false;
      }
    }
  }
  return true;
}

bool DenseQpSolver::validate(const DenseQp& qp, bool check_hessian, bool check_constraints) {
  if (!validateSizes(qp) || (check_hessian && !validateHessian(qp))) return false;
  char* msg = message_.data();
  const std::size_t len = message_.size();
  int col = 0;
  int row = 0;
  if ((row = firstNonFinite(qp.g, col)) >= 0) {
    std::snprintf(msg, len, "g[%d] = %g is not finite", row, qp.g[row]);
    return false;
  }
  if (check_constraints && (row = firstNonFinite(qp.A, col)) >= 0) {
    std::snprintf(msg, len, "A(%d,%d) = %g is not finite", row, col, qp.A(row, col));
    return false;
  }
  auto checkBounds = [&](const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, const char* lo_name,
                         const char* hi_name) {
    for (int i = 0; i < lo.size(); ++i) {
      if (std::isnan(lo[i]) || lo[i] == kInf) {
        std::snprintf(msg, len, "%s[%d] = %g is not a lower bound", lo_name, i, lo[i]);
        return false;
      }
      if (std::isnan(hi[i]) || hi[i] == -kInf) {
        std::snprintf(msg, len, "%s[%d] = %g is not an upper bound", hi_name, i, hi[i]);
        return false;
      }
      if (lo[i] > hi[i]) {
        std::snprintf(msg, len, "%s[%d] = %g > %s[%d] = %g", lo_name, i, lo[i], hi_name, i, hi[i]);
        return false;
      }
    }
    return true;
  };
  if (!checkBounds(qp.lb, qp.ub, "lb", "ub")) return false;
  if (!checkBounds(qp.lbA, qp.ubA, "lbA", "ubA")) return false;
  msg[0] = '\0';
  return true;
}

DenseQpSolver::Kkt DenseQpSolver::kkt(const DenseQp& qp) const {
  Kkt k{0.0, 0.0, 0.0};
  auto sideTerms = [&k](double v, double lo, double hi, double y) {
    k.primal = std::max({k.primal, lo - v, v - hi});
    if (y > 0.0) {
      k.complementarity = std::max(k.complementarity, hi == kInf ? y : y * std::abs(hi - v));
    } else if (y < 0.0) {
      k.complementarity = std::max(k.complementarity, lo == -kInf ? -y : -y * std::abs(v - lo));
    }
  };
  for (int j = 0; j < nv_; ++j) {
    const double s = qp.H.row(j).dot(x_) + qp.g[j] + y_bounds_[j] + qp.A.col(j).dot(y_constraints_);
    k.stationarity = std::max(k.stationarity, std::abs(s));
    sideTerms(x_[j], qp.lb[j], qp.ub[j], y_bounds_[j]);
  }
  for (int i = 0; i < nc_; ++i) {
    sideTerms(qp.A.row(i).dot(x_), qp.lbA[i], qp.ubA[i], y_constraints_[i]);
  }
  return k;
}

}  // namespace so3nmpc::qp
