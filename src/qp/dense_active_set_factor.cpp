#include <Eigen/Core>
#include <cmath>

#include "so3nmpc/qp/detail/active_set_factor.hpp"

namespace so3nmpc::qp::detail {

namespace {
/// (c, s) with [c s; −s c] [a; b] = [h; 0], h = hypot(a, b) ≥ 0.
inline double givens(double a, double b, double& c, double& s) {
  const double h = std::hypot(a, b);
  c = a / h;
  s = b / h;
  return h;
}
}  // namespace

ActiveSetFactor::ActiveSetFactor(int n) : n_(n), J_(n, n), R_(n, n) {
  J_.setZero();
  R_.setZero();
}

void ActiveSetFactor::reset(const Eigen::MatrixXd& J0) {
  J_ = J0;
  q_ = 0;
}

void ActiveSetFactor::projectBound(int i, double sign, Eigen::VectorXd& d) const {
  for (int k = 0; k < n_; ++k) d[k] = sign * J_(i, k);
}

void ActiveSetFactor::projectNormal(const Eigen::Ref<const Eigen::VectorXd>& a, double sign,
                                    Eigen::VectorXd& d) const {
  d.noalias() = J_.transpose() * a;
  if (sign < 0.0) d = -d;
}

double ActiveSetFactor::freeNorm(const Eigen::VectorXd& d) const {
  return d.segment(q_, n_ - q_).norm();
}

void ActiveSetFactor::directions(const Eigen::VectorXd& d, Eigen::VectorXd& z,
                                 Eigen::VectorXd& r) const {
  if (q_ < n_) {
    z.noalias() = J_.rightCols(n_ - q_) * d.segment(q_, n_ - q_);
  } else {
    z.setZero();
  }
  if (q_ > 0) {
    r.head(q_) = d.head(q_);
    R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(r.head(q_));
  }
}

void ActiveSetFactor::rotateColumns(int i, int j, double c, double s) {
  double* ci = J_.col(i).data();
  double* cj = J_.col(j).data();
  for (int k = 0; k < n_; ++k) {
    const double a = ci[k];
    const double b = cj[k];
    ci[k] = c * a + s * b;
    cj[k] = -s * a + c * b;
  }
}

void ActiveSetFactor::append(Eigen::VectorXd& d) {
  // Fold d[q..n) into d[q], bottom up, each nonzero into the next lower nonzero (or into d[q]);
  // the rotations only touch columns q..n of J, so J₁ (and hence R) stay untouched. Skipping the
  // zeros matters: the image of a bound whose row of J is still sparse (the slack variable of a
  // soft row is uncoupled in H, so its row of L⁻ᵀ has one entry) costs one rotation, not n − q.
  int j = n_ - 1;
  while (j > q_) {
    if (d[j] == 0.0) {
      --j;
      continue;
    }
    int i = j - 1;
    while (i > q_ && d[i] == 0.0) --i;
    double c = 0.0;
    double s = 0.0;
    d[i] = givens(d[i], d[j], c, s);
    d[j] = 0.0;
    rotateColumns(i, j, c, s);
    j = i;
  }
  R_.col(q_).head(q_ + 1) = d.head(q_ + 1);
  ++q_;
}

void ActiveSetFactor::remove(int pos, Eigen::VectorXd* d) {
  // Drop column pos of R; the columns after it are shifted left, leaving an upper Hessenberg
  // block that row rotations (mirrored on the columns of J) make triangular again.
  for (int k = pos; k + 1 < q_; ++k) R_.col(k).head(k + 2) = R_.col(k + 1).head(k + 2);
  for (int k = pos; k + 1 < q_; ++k) {
    const double b = R_(k + 1, k);
    if (b == 0.0) continue;
    double c = 0.0;
    double s = 0.0;
    R_(k, k) = givens(R_(k, k), b, c, s);
    R_(k + 1, k) = 0.0;
    for (int col = k + 1; col + 1 < q_; ++col) {
      const double top = R_(k, col);
      const double bot = R_(k + 1, col);
      R_(k, col) = c * top + s * bot;
      R_(k + 1, col) = -s * top + c * bot;
    }
    rotateColumns(k, k + 1, c, s);
    if (d != nullptr) {
      const double top = (*d)[k];
      const double bot = (*d)[k + 1];
      (*d)[k] = c * top + s * bot;
      (*d)[k + 1] = -s * top + c * bot;
    }
  }
  --q_;
}

void ActiveSetFactor::solveEquality(const Eigen::VectorXd& lin, const Eigen::VectorXd& b,
                                    Eigen::VectorXd& x, Eigen::VectorXd& u,
                                    Eigen::VectorXd& work) const {
  // work = Jᵀ lin; then overwrite its head with w = R⁻ᵀ b and negate its tail, so x = J · work.
  work.noalias() = J_.transpose() * lin;
  if (q_ > 0) {
    u.head(q_) = b.head(q_);
    R_.topLeftCorner(q_, q_).transpose().triangularView<Eigen::Lower>().solveInPlace(u.head(q_));
    // u currently holds w; the multipliers are R⁻¹ (w + J₁ᵀ lin).
    for (int k = 0; k < q_; ++k) {
      const double w = u[k];
      u[k] = w + work[k];
      work[k] = w;
    }
    R_.topLeftCorner(q_, q_).triangularView<Eigen::Upper>().solveInPlace(u.head(q_));
  }
  for (int k = q_; k < n_; ++k) work[k] = -work[k];
  x.noalias() = J_ * work;
}

}  // namespace so3nmpc::qp::detail
