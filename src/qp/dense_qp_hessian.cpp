// Hessian factorisation for DenseQpSolver: L Lᵀ = H + ρI and J0 = L⁻ᵀ, in preallocated buffers.
//
// A trailing block of variables that H does not couple to any other (rows with nothing left of
// the diagonal, e.g. the slack variables of a condensed QP) is diagonal in L and in L⁻ᵀ: the
// O(n³) work is confined to the leading coupled block of size b, the rest costs O(n − b).
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "so3nmpc/qp/dense_qp_solver.hpp"

namespace so3nmpc::qp {

namespace {
/// Smallest b such that every row i >= b of H is zero left of its diagonal.
int coupledBlockSize(const Eigen::MatrixXd& H) {
  int b = static_cast<int>(H.rows());
  while (b > 0) {
    const int i = b - 1;
    if (i > 0 && H.row(i).head(i).cwiseAbs().maxCoeff() != 0.0) break;
    --b;
  }
  return b;
}
}  // namespace

bool DenseQpSolver::choleskyInPlace(double rho, double min_pivot) {
  // Eigen's blocked in-place LLT on the coupled block (its work buffers live on the stack at
  // these sizes: no heap); below and right of the block L is zero off the diagonal.
  const int n = nv_;
  const int b = coupled_;
  for (int j = 0; j < n; ++j) L_(j, j) += rho;
  for (int j = 1; j < n; ++j) L_.col(j).head(j).setZero();
  if (b > 0) {
    Eigen::Ref<Eigen::MatrixXd> block = L_.topLeftCorner(b, b);
    const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(block);  // in place: no copy
    if (llt.info() != Eigen::Success) return false;
  }
  for (int k = 0; k < n; ++k) {
    const double pivot = k < b ? L_(k, k) * L_(k, k) : L_(k, k);
    if (!(pivot > 0.0) || pivot < min_pivot) return false;
    if (k >= b) L_(k, k) = std::sqrt(pivot);
  }
  return true;
}

bool DenseQpSolver::factorise(const DenseQp& qp) {
  const int n = nv_;
  active_factor_current_ = false;  // J = L⁻ᵀQ belongs to the old L
  double max_diag = 0.0;
  for (int j = 0; j < n; ++j) max_diag = std::max(max_diag, std::abs(qp.H(j, j)));
  coupled_ = coupledBlockSize(qp.H);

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

  // J0 = L⁻ᵀ: J0 Lᵀ = I by Eigen's blocked triangular solve on the coupled block.
  const int b = coupled_;
  for (int k = 0; k < n; ++k) work_[k] = 1.0 / L_(k, k);
  J0_.setZero();
  if (b > 0) {
    auto J0b = J0_.topLeftCorner(b, b);
    J0b.setIdentity();
    const auto Lb = L_.topLeftCorner(b, b).triangularView<Eigen::Lower>();
    Lb.transpose().solveInPlace<Eigen::OnTheRight>(J0b);
  }
  for (int k = b; k < n; ++k) J0_(k, k) = work_[k];
  factor_valid_ = true;
  return true;
}

}  // namespace so3nmpc::qp
