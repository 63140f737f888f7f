// Hessian factorisation for DenseQpSolver: L Lᵀ = H + ρI and J0 = L⁻ᵀ, in preallocated buffers.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "so3nmpc/qp/dense_qp_solver.hpp"

namespace so3nmpc::qp {

bool DenseQpSolver::choleskyInPlace(double rho, double min_pivot) {
  // Right-looking outer-product form: every update is an axpy on a contiguous column segment.
  const int n = nv_;
  for (int j = 0; j < n; ++j) L_(j, j) += rho;
  for (int k = 0; k < n; ++k) {
    const double pivot = L_(k, k);
    if (!(pivot > 0.0) || pivot < min_pivot) return false;
    const double lkk = std::sqrt(pivot);
    L_(k, k) = lkk;
    const int below = n - k - 1;
    if (below == 0) break;
    L_.col(k).tail(below) /= lkk;
    for (int j = k + 1; j < n; ++j) {
      const double ljk = L_(j, k);
      if (ljk != 0.0) L_.col(j).segment(j, n - j) -= ljk * L_.col(k).segment(j, n - j);
    }
  }
  for (int j = 1; j < n; ++j) L_.col(j).head(j).setZero();
  return true;
}

bool DenseQpSolver::factorise(const DenseQp& qp) {
  const int n = nv_;
  double max_diag = 0.0;
  for (int j = 0; j < n; ++j) max_diag = std::max(max_diag, std::abs(qp.H(j, j)));

  // Strictly convex and well enough conditioned: Goldfarb–Idnani on H itself.
  bool ok = false;
  if (max_diag > 0.0) {
    L_.triangularView<Eigen::Lower>() = qp.H.triangularView<Eigen::Lower>();
    rho_ = 0.0;
    ok = choleskyInPlace(0.0, settings_.positive_definite_tolerance * max_diag);
  }
  if (!ok) {
    // Singular (or nearly): proximal regularisation. A pivot of H + ρI below ρ/2 means H has an
    // eigenvalue below −ρ/2, i.e. it is not positive semidefinite.
    const double scale = max_diag > 0.0 ? max_diag : std::max(1.0, qp.g.lpNorm<Eigen::Infinity>());
    rho_ = settings_.prox_regularization * scale;
    L_.triangularView<Eigen::Lower>() = qp.H.triangularView<Eigen::Lower>();
    if (!choleskyInPlace(rho_, 0.5 * rho_)) {
      std::snprintf(message_.data(), message_.size(),
                    "H is not positive semidefinite (Cholesky of H + %.3g I failed)", rho_);
      factor_valid_ = false;
      return false;
    }
  }

  // J0 = L⁻ᵀ: column j of L⁻¹ by forward substitution on e_j, then an in-place transpose.
  J0_.setZero();
  for (int j = 0; j < n; ++j) {
    J0_(j, j) = 1.0;
    for (int k = j; k < n; ++k) {
      const double xk = J0_(k, j) / L_(k, k);
      J0_(k, j) = xk;
      const int below = n - k - 1;
      if (below > 0 && xk != 0.0) J0_.col(j).tail(below) -= xk * L_.col(k).tail(below);
    }
  }
  for (int j = 0; j < n; ++j) {
    for (int i = j + 1; i < n; ++i) std::swap(J0_(i, j), J0_(j, i));
  }
  factor_valid_ = true;
  return true;
}

}  // namespace so3nmpc::qp
