// Goldfarb–Idnani dual active-set iterations and the proximal outer loop (see the header).
//
// Constraint numbering: index k < nv is the bound on x_k (normal e_k), index k ≥ nv is row
// k − nv of A. An active constraint is stored in the form n_jᵀx ≥ b_j with u_j ≥ 0:
//   lower side:  n = +a, b = lower bound;   upper side:  n = −a, b = −upper bound;
//   equality (lb == ub): n = +a, b = lb, u free, never dropped.
#include "so3nmpc/qp/dense_qp_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace so3nmpc::qp {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

void requirePositive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("DenseQpSettings.") + name + " = " + std::to_string(v) +
                                " must be positive and finite");
  }
}
}  // namespace

DenseQpSolver::DenseQpSolver(int nv, int nc, DenseQpSettings s)
    : nv_(nv), nc_(nc), settings_(s), factor_(std::max(nv, 1)) {
  if (nv < 1) throw std::invalid_argument("DenseQpSolver: nv = " + std::to_string(nv) + " must be >= 1");
  if (nc < 0) throw std::invalid_argument("DenseQpSolver: nc = " + std::to_string(nc) + " must be >= 0");
  if (s.max_iterations < 1) throw std::invalid_argument("DenseQpSettings.max_iterations must be >= 1");
  if (s.max_prox_iterations < 1) {
    throw std::invalid_argument("DenseQpSettings.max_prox_iterations must be >= 1");
  }
  requirePositive(s.primal_tolerance, "primal_tolerance");
  requirePositive(s.dual_tolerance, "dual_tolerance");
  requirePositive(s.dependency_tolerance, "dependency_tolerance");
  requirePositive(s.positive_definite_tolerance, "positive_definite_tolerance");
  requirePositive(s.prox_regularization, "prox_regularization");
  requirePositive(s.stationarity_tolerance, "stationarity_tolerance");
  requirePositive(s.symmetry_tolerance, "symmetry_tolerance");

  const int m = nv + nc;
  L_ = Eigen::MatrixXd::Zero(nv, nv);
  J0_ = Eigen::MatrixXd::Zero(nv, nv);
  active_index_ = Eigen::VectorXi::Zero(nv);
  active_side_ = Eigen::VectorXi::Zero(nv);
  active_rhs_ = Eigen::VectorXd::Zero(nv);
  u_ = Eigen::VectorXd::Zero(nv);
  state_ = Eigen::VectorXi::Zero(m);
  warm_index_ = Eigen::VectorXi::Zero(nv);
  warm_side_ = Eigen::VectorXi::Zero(nv);
  At_ = Eigen::MatrixXd::Zero(nv, nc);
  row_norm_ = Eigen::VectorXd::Zero(nc);
  Ax_ = Eigen::VectorXd::Zero(nc);
  lin_ = Eigen::VectorXd::Zero(nv);
  x_prox_ = Eigen::VectorXd::Zero(nv);
  prox_step_ = Eigen::VectorXd::Zero(nv);
  d_ = Eigen::VectorXd::Zero(nv);
  z_ = Eigen::VectorXd::Zero(nv);
  r_ = Eigen::VectorXd::Zero(nv);
  work_ = Eigen::VectorXd::Zero(nv);
  x_ = Eigen::VectorXd::Zero(nv);
  y_bounds_ = Eigen::VectorXd::Zero(nv);
  y_constraints_ = Eigen::VectorXd::Zero(nc);
  std::snprintf(message_.data(), message_.size(), "not solved yet");
}

void DenseQpSolver::resetWarmStart() {
  warm_count_ = 0;
  have_prox_centre_ = false;
  active_factor_current_ = false;
}

// ---------------------------------------------------------------------------------------------
// Constraint access

double DenseQpSolver::rhs(const DenseQp& qp, int index, Side side) const {
  const bool bound = index < nv_;
  const int i = bound ? index : index - nv_;
  if (side == Side::kUpper) return bound ? -qp.ub[i] : -qp.ubA[i];
  return bound ? qp.lb[i] : qp.lbA[i];
}

double DenseQpSolver::slack(const DenseQp& qp, int index, Side side) const {
  const double v = index < nv_ ? x_[index] : At_.col(index - nv_).dot(x_);
  return (side == Side::kUpper ? -v : v) - rhs(qp, index, side);
}

void DenseQpSolver::normalImage(int index, Side side, Eigen::VectorXd& d) const {
  const double sign = side == Side::kUpper ? -1.0 : 1.0;
  if (index < nv_) {
    factor_.projectBound(index, sign, d);
  } else {
    factor_.projectNormal(At_.col(index - nv_), sign, d);
  }
}

void DenseQpSolver::prepareConstraints(const DenseQp& qp) {
  At_ = qp.A.transpose();
  for (int i = 0; i < nc_; ++i) row_norm_[i] = At_.col(i).norm();
  constraints_prepared_ = true;
}

bool DenseQpSolver::activeSetStillValid(const DenseQp& qp) const {
  for (int k = 0; k < nv_ + nc_; ++k) {
    const bool bound = k < nv_;
    const int i = bound ? k : k - nv_;
    const double lo = bound ? qp.lb[i] : qp.lbA[i];
    const double hi = bound ? qp.ub[i] : qp.ubA[i];
    const Side side = static_cast<Side>(state_[k]);
    if (lo == hi) {
      if (side != Side::kEquality && (bound || row_norm_[i] > 0.0)) return false;
      continue;
    }
    if (side == Side::kEquality) return false;
    if (side == Side::kLower && lo == -kInf) return false;
    if (side == Side::kUpper && hi == kInf) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Active-set bookkeeping

void DenseQpSolver::dropActive(int pos, Eigen::VectorXd* d) {
  const int q = factor_.size();
  state_[active_index_[pos]] = static_cast<int>(Side::kNone);
  factor_.remove(pos, d);
  for (int j = pos; j + 1 < q; ++j) {
    active_index_[j] = active_index_[j + 1];
    active_side_[j] = active_side_[j + 1];
    active_rhs_[j] = active_rhs_[j + 1];
    u_[j] = u_[j + 1];
  }
}

void DenseQpSolver::initialiseActiveSet(const DenseQp& qp) {
  factor_.reset(J0_);
  state_.setZero();
  auto tryAppend = [&](int index, Side side) {
    normalImage(index, side, d_);
    const double free = factor_.freeNorm(d_);
    if (!(free > settings_.dependency_tolerance * d_.norm())) return;  // dependent: skip
    const int q = factor_.size();
    factor_.append(d_);
    active_index_[q] = index;
    active_side_[q] = static_cast<int>(side);
    active_rhs_[q] = rhs(qp, index, side);
    u_[q] = 0.0;
    state_[index] = static_cast<int>(side);
  };
  // Equalities first: they are never dropped. Dependent ones are skipped here and behave as
  // two-sided inequalities later (an inconsistent one is then reported infeasible).
  for (int k = nv_ - 1; k >= 0; --k) {  // decreasing: see finish()
    if (qp.lb[k] == qp.ub[k]) tryAppend(k, Side::kEquality);
  }
  for (int i = 0; i < nc_; ++i) {
    if (qp.lbA[i] == qp.ubA[i] && row_norm_[i] > 0.0) tryAppend(nv_ + i, Side::kEquality);
  }
  // The previous active set, as long as the side it was active on still exists.
  for (int w = 0; w < warm_count_; ++w) {
    const int k = warm_index_[w];
    const Side side = static_cast<Side>(warm_side_[w]);
    if (state_[k] != static_cast<int>(Side::kNone)) continue;
    const bool bound = k < nv_;
    const int i = bound ? k : k - nv_;
    const double lo = bound ? qp.lb[i] : qp.lbA[i];
    const double hi = bound ? qp.ub[i] : qp.ubA[i];
    if (lo == hi) continue;
    if (side == Side::kLower && lo == -kInf) continue;
    if (side == Side::kUpper && hi == kInf) continue;
    if (!bound && row_norm_[i] == 0.0) continue;
    tryAppend(k, side);
  }
}

void DenseQpSolver::equalitySolutionAndDrop() {
  while (true) {
    factor_.solveEquality(lin_, active_rhs_, x_, u_, work_);
    const int q = factor_.size();
    double scale = 1.0;
    for (int j = 0; j < q; ++j) scale = std::max(scale, std::abs(u_[j]));
    int worst = -1;
    double worst_u = -settings_.dual_tolerance * scale;
    for (int j = 0; j < q; ++j) {
      if (active_side_[j] == static_cast<int>(Side::kEquality)) continue;
      if (u_[j] < worst_u) {
        worst_u = u_[j];
        worst = j;
      }
    }
    if (worst < 0) return;
    dropActive(worst, nullptr);
    ++iterations_;
  }
}

bool DenseQpSolver::mostViolated(const DenseQp& qp, int& index, Side& side) {
  const double tol = settings_.primal_tolerance;
  double best = 0.0;
  bool found = false;
  auto consider = [&](int k, double v, double lo, double hi, double norm) {
    if (lo > -kInf) {
      const double viol = lo - v;
      if (viol > tol * std::max(1.0, std::abs(lo)) && viol / norm > best) {
        best = viol / norm;
        index = k;
        side = Side::kLower;
        found = true;
      }
    }
    if (hi < kInf) {
      const double viol = v - hi;
      if (viol > tol * std::max(1.0, std::abs(hi)) && viol / norm > best) {
        best = viol / norm;
        index = k;
        side = Side::kUpper;
        found = true;
      }
    }
  };
  for (int k = 0; k < nv_; ++k) {
    if (state_[k] == static_cast<int>(Side::kNone)) consider(k, x_[k], qp.lb[k], qp.ub[k], 1.0);
  }
  if (nc_ > 0) Ax_.noalias() = At_.transpose() * x_;
  for (int i = 0; i < nc_; ++i) {
    if (state_[nv_ + i] != static_cast<int>(Side::kNone) || row_norm_[i] == 0.0) continue;
    consider(nv_ + i, Ax_[i], qp.lbA[i], qp.ubA[i], row_norm_[i]);
  }
  return found;
}

// ---------------------------------------------------------------------------------------------
// Dual iterations

QpStatus DenseQpSolver::dualIterations(const DenseQp& qp) {
  int p = 0;
  Side side = Side::kNone;
  while (mostViolated(qp, p, side)) {
    normalImage(p, side, d_);
    double u_new = 0.0;
    while (true) {
      if (iterations_ >= settings_.max_iterations) {
        std::snprintf(message_.data(), message_.size(), "%d active-set changes without optimality",
                      iterations_);
        return QpStatus::kIterationLimit;
      }
      factor_.directions(d_, z_, r_);
      const int q = factor_.size();
      const double free = factor_.freeNorm(d_);
      const bool dependent = !(free > settings_.dependency_tolerance * d_.norm());

      // Partial step: the largest dual step keeping every active inequality multiplier ≥ 0.
      double r_max = 0.0;
      for (int j = 0; j < q; ++j) r_max = std::max(r_max, std::abs(r_[j]));
      double t1 = kInf;
      int drop = -1;
      for (int j = 0; j < q; ++j) {
        if (active_side_[j] == static_cast<int>(Side::kEquality)) continue;
        if (r_[j] > 1e-12 * r_max) {
          const double ratio = u_[j] / r_[j];
          if (ratio < t1) {
            t1 = ratio;
            drop = j;
          }
        }
      }
      // Full step: the primal step that makes constraint p active.
      const double t2 = dependent ? kInf : std::max(0.0, -slack(qp, p, side) / (free * free));
      if (t1 == kInf && t2 == kInf) {
        std::snprintf(message_.data(), message_.size(),
                      "%s %d (%s side) cannot be satisfied together with the active constraints",
                      p < nv_ ? "bound" : "row", p < nv_ ? p : p - nv_,
                      side == Side::kUpper ? "upper" : "lower");
        return QpStatus::kInfeasible;
      }
      const double t = std::min(t1, t2);
      if (!dependent) x_ += t * z_;
      for (int j = 0; j < q; ++j) u_[j] -= t * r_[j];
      u_new += t;
      ++iterations_;
      if (t2 <= t1) {
        factor_.append(d_);
        active_index_[q] = p;
        active_side_[q] = static_cast<int>(side);
        active_rhs_[q] = rhs(qp, p, side);
        u_[q] = u_new;
        state_[p] = static_cast<int>(side);
        break;
      }
      u_[drop] = 0.0;
      dropActive(drop, &d_);
    }
  }
  return QpStatus::kSolved;
}

QpStatus DenseQpSolver::solveSubproblem(const DenseQp& qp) {
  equalitySolutionAndDrop();
  // The incremental updates of x and u drift by round-off; recomputing them from the final
  // active set and re-checking is cheap (O(n²)) and repeated at most a few times.
  constexpr int kRefinements = 3;
  for (int pass = 0; pass < kRefinements; ++pass) {
    const QpStatus s = dualIterations(qp);
    if (s != QpStatus::kSolved) return s;
    const int before = iterations_;
    equalitySolutionAndDrop();
    int p = 0;
    Side side = Side::kNone;
    if (iterations_ == before && !mostViolated(qp, p, side)) return QpStatus::kSolved;
  }
  return dualIterations(qp);
}

// ---------------------------------------------------------------------------------------------
// Driver

double DenseQpSolver::rayLength(const DenseQp& qp, const Eigen::VectorXd& dir) {
  // Longest t ≥ 0 with x_ + t·dir feasible for every inactive constraint (active ones stay
  // satisfied: dir lies in their null space).
  double t = kInf;
  const double scale = dir.lpNorm<Eigen::Infinity>();
  const double eps = 1e-12 * scale;
  auto limit = [&](double v, double rate, double lo, double hi, double norm) {
    if (rate < -eps * norm && lo > -kInf) t = std::min(t, std::max(0.0, (v - lo) / -rate));
    if (rate > eps * norm && hi < kInf) t = std::min(t, std::max(0.0, (hi - v) / rate));
  };
  for (int k = 0; k < nv_; ++k) {
    if (state_[k] == static_cast<int>(Side::kNone)) limit(x_[k], dir[k], qp.lb[k], qp.ub[k], 1.0);
  }
  if (nc_ > 0) Ax_.noalias() = At_.transpose() * x_;
  for (int i = 0; i < nc_; ++i) {
    if (state_[nv_ + i] != static_cast<int>(Side::kNone)) continue;
    limit(Ax_[i], At_.col(i).dot(dir), qp.lbA[i], qp.ubA[i], row_norm_[i]);
  }
  return t;
}

QpStatus DenseQpSolver::proximalIterations(const DenseQp& qp) {
  const double target = settings_.stationarity_tolerance * std::max(1.0, qp.g.lpNorm<Eigen::Infinity>());
  int repeats = 0;
  prox_step_.setZero();
  while (prox_iterations_ < settings_.max_prox_iterations) {
    lin_ = qp.g - rho_ * x_prox_;
    ++prox_iterations_;
    const int changes = iterations_;
    const QpStatus s = solveSubproblem(qp);
    if (s != QpStatus::kSolved) return s;
    // The stationarity residual of x_ for the original problem is ρ(x_ − x_prox_).
    work_ = x_ - x_prox_;
    const double step = work_.lpNorm<Eigen::Infinity>();
    x_prox_ = x_;
    if (rho_ * step <= target) return QpStatus::kSolved;

    // The same step again on the same active set is a ray of zero curvature on the active face
    // (the proximal map is the identity along it). Jump along it to the first constraint it
    // meets; if none does and the objective decreases along it, the QP is unbounded below.
    const bool same = iterations_ == changes &&
                      (work_ - prox_step_).lpNorm<Eigen::Infinity>() <= 1e-9 * step;
    prox_step_ = work_;
    repeats = same ? repeats + 1 : 0;
    if (repeats < 2) continue;
    repeats = 0;
    const double t = rayLength(qp, prox_step_);
    if (t == kInf) {
      z_.noalias() = qp.H * x_;
      if ((z_ + qp.g).dot(prox_step_) < 0.0) {
        std::snprintf(message_.data(), message_.size(),
                      "unbounded below: a feasible ray of zero curvature decreases the objective");
        return QpStatus::kIterationLimit;
      }
      continue;
    }
    x_prox_ += t * prox_step_;
  }
  std::snprintf(message_.data(), message_.size(), "%d proximal iterations without stationarity",
                prox_iterations_);
  return QpStatus::kIterationLimit;
}

bool DenseQpSolver::prepareHessian(const DenseQp& qp) {
  return validateSizes(qp) && validateHessian(qp) && factorise(qp);
}

QpStatus DenseQpSolver::solve(const DenseQp& qp, DenseQpReuse reuse) {
  const bool keep_hessian = reuse != DenseQpReuse::kNothing && factor_valid_;
  const bool keep_constraints =
      keep_hessian && reuse == DenseQpReuse::kHessianAndConstraints && constraints_prepared_;
  if (!validate(qp, !keep_hessian, !keep_constraints) || (!keep_hessian && !factorise(qp))) {
    status_ = QpStatus::kInvalidInput;
    return status_;
  }
  if (!keep_constraints) {
    prepareConstraints(qp);
    active_factor_current_ = false;  // R = J₁ᵀN belongs to the old normals
  }
  iterations_ = 0;
  prox_iterations_ = 0;
  factor_reused_ = false;

  for (int i = 0; i < nc_; ++i) {
    const double tol = settings_.primal_tolerance;
    if (row_norm_[i] == 0.0 && (qp.lbA[i] > tol * std::max(1.0, std::abs(qp.lbA[i])) ||
                                -qp.ubA[i] > tol * std::max(1.0, std::abs(qp.ubA[i])))) {
      std::snprintf(message_.data(), message_.size(),
                    "row %d of A is zero but 0 is outside [lbA, ubA] = [%g, %g]", i, qp.lbA[i],
                    qp.ubA[i]);
      finish(qp, QpStatus::kInfeasible);
      return status_;
    }
  }

  if (have_prox_centre_) {
    x_prox_ = x_;
  } else {
    x_prox_.setZero();
  }
  factor_reused_ = keep_constraints && active_factor_current_ &&
                   factor_reuses_ < kMaxFactorReuses && activeSetStillValid(qp);
  if (factor_reused_) {
    // J and R depend only on the Hessian factor and the active normals: only the right-hand
    // sides of the active constraints moved.
    for (int j = 0; j < factor_.size(); ++j) {
      active_rhs_[j] = rhs(qp, active_index_[j], static_cast<Side>(active_side_[j]));
    }
    ++factor_reuses_;
  } else {
    initialiseActiveSet(qp);
    factor_reuses_ = 0;
  }
  active_factor_current_ = false;  // until finish() says the factor is a valid final one

  QpStatus s = QpStatus::kIterationLimit;
  if (rho_ == 0.0) {
    lin_ = qp.g;
    prox_iterations_ = 1;
    s = solveSubproblem(qp);
  } else {
    s = proximalIterations(qp);
  }
  finish(qp, s);
  return status_;
}

void DenseQpSolver::finish(const DenseQp& qp, QpStatus s) {
  status_ = s;
  y_bounds_.setZero();
  y_constraints_.setZero();
  const int q = factor_.size();
  if (s != QpStatus::kInfeasible) {
    for (int j = 0; j < q; ++j) {
      const int k = active_index_[j];
      const double y = active_side_[j] == static_cast<int>(Side::kUpper) ? u_[j] : -u_[j];
      if (k < nv_) {
        y_bounds_[k] = y;
      } else {
        y_constraints_[k - nv_] = y;
      }
    }
  }
  work_.noalias() = qp.H * x_;
  objective_ = 0.5 * x_.dot(work_) + qp.g.dot(x_);

  if (s == QpStatus::kSolved || s == QpStatus::kIterationLimit) {
    // Stored bounds first, by decreasing variable index, then rows, not in the order they
    // became active. J = L⁻ᵀ is upper triangular, so the image of the bound on the last
    // variable has a single entry, and each bound appended after it in decreasing order still
    // has a single one in the free part: every bound costs one rotation (ActiveSetFactor::append)
    // instead of up to n − q, as long as the rows have not mixed the columns of J yet.
    warm_count_ = 0;
    for (int j = 0; j < nv_ + nc_; ++j) {
      const int k = j < nv_ ? nv_ - 1 - j : j;
      const int side = state_[k];
      if (side == static_cast<int>(Side::kNone) || side == static_cast<int>(Side::kEquality)) {
        continue;
      }
      warm_index_[warm_count_] = k;
      warm_side_[warm_count_] = side;
      ++warm_count_;
    }
    have_prox_centre_ = true;
    active_factor_current_ = true;
    if (s == QpStatus::kSolved) message_[0] = '\0';
  } else {
    resetWarmStart();
  }
}

}  // namespace so3nmpc::qp
