#include "so3nmpc/control/wrench_allocation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace so3nmpc {

Vec4 axisRanges(const Vehicle& vehicle) {
  const AllocationMatrix& A = vehicle.allocation();
  Vec4 s;
  for (int k = 0; k < 4; ++k) {
    double pos = 0.0, neg = 0.0;
    for (int i = 0; i < vehicle.rotorCount(); ++i) (A(k, i) > 0.0 ? pos : neg) += std::abs(A(k, i));
    s(k) = vehicle.params().f_max_N * std::max(pos, neg);
  }
  return s;
}

AllocationMethod allocationMethodFromString(const char* name) {
  if (std::strcmp(name, "prioritized") == 0) return AllocationMethod::kPrioritized;
  if (std::strcmp(name, "pseudo_inverse_clip") == 0) return AllocationMethod::kPseudoInverseClip;
  throw std::invalid_argument(std::string("unknown allocation method '") + name +
                              "' (known: prioritized, pseudo_inverse_clip)");
}

const char* toString(AllocationMethod m) {
  return m == AllocationMethod::kPrioritized ? "prioritized" : "pseudo_inverse_clip";
}

WrenchAllocator::WrenchAllocator(const Vehicle& vehicle, AllocationMethod method,
                                 const AllocationWeights& weights)
    : n_(vehicle.rotorCount()),
      method_(method),
      f_min_(vehicle.params().f_min_N),
      f_max_(vehicle.params().f_max_N),
      A_(vehicle.allocation()) {
  const std::pair<const char*, double> w[] = {{"roll_pitch", weights.roll_pitch},
                                              {"thrust", weights.thrust},
                                              {"yaw", weights.yaw},
                                              {"regularization", weights.regularization}};
  for (const auto& [name, value] : w) {
    if (!(std::isfinite(value) && value > 0.0)) {
      std::ostringstream e;
      e << "allocation weight " << name << " must be positive, got " << value;
      throw std::invalid_argument(e.str());
    }
  }
  const Eigen::Matrix4d AAt = A_ * A_.transpose();
  A_pinv_ = A_.transpose() * AAt.inverse();
  // Residuals compare as fractions of what each axis can reach.
  const Vec4 s = axisRanges(vehicle);
  const double wk[4] = {weights.thrust, weights.roll_pitch, weights.roll_pitch, weights.yaw};
  for (int k = 0; k < 4; ++k) D_(k) = std::sqrt(wk[k]) / s(k);
  eps_ = weights.regularization / (f_max_ * f_max_);
  const AllocationMatrix DA = D_.asDiagonal() * A_;
  H_ = DA.transpose() * DA;
  H_.diagonal().array() += eps_;
  resetBounds();
}

void WrenchAllocator::setRotorBounds(int rotor, double lower_N, double upper_N) {
  if (rotor < 0 || rotor >= n_) {
    std::ostringstream e;
    e << "allocation: rotor must be in [0, " << n_ - 1 << "], got " << rotor;
    throw std::invalid_argument(e.str());
  }
  const double lo = std::clamp(lower_N, f_min_, f_max_);
  lo_(rotor) = lo;
  hi_(rotor) = std::clamp(upper_N, lo, f_max_);
}

void WrenchAllocator::resetBounds() {
  lo_ = RotorVec::Constant(n_, f_min_);
  hi_ = RotorVec::Constant(n_, f_max_);
}

RotorVec WrenchAllocator::allocate(const Vec4& wrench) {
  iterations_ = 0;
  saturated_ = false;
  if (!wrench.allFinite()) {
    saturated_ = true;
    return lo_;
  }
  const RotorVec f_exact = A_pinv_ * wrench;
  const bool fits = ((f_exact - lo_).array() >= -1e-12).all() &&
                    ((hi_ - f_exact).array() >= -1e-12).all();
  if (fits) return f_exact.cwiseMax(lo_).cwiseMin(hi_);
  saturated_ = true;
  if (method_ == AllocationMethod::kPseudoInverseClip) return f_exact.cwiseMax(lo_).cwiseMin(hi_);
  const Vec4 Dw = D_.cwiseProduct(wrench);
  const RotorVec g = -(A_.transpose() * D_.asDiagonal() * Dw) - eps_ * f_exact;
  return solveBoxQp(g, f_exact);
}

RotorVec WrenchAllocator::solveBoxQp(const RotorVec& g, const RotorVec& start) {
  // Primal active set for min 1/2 f^T H f + g^T f over the box. H is positive definite, so
  // each free subproblem has a unique solution and the method ends in finitely many steps.
  enum : int { kFree = 0, kLower = -1, kUpper = 1, kFixed = 2 };
  std::array<int, kMaxRotors> st{};
  RotorVec x = start.cwiseMax(lo_).cwiseMin(hi_);
  for (int i = 0; i < n_; ++i) {
    if (hi_(i) - lo_(i) <= 1e-12) {
      st[i] = kFixed;
      x(i) = lo_(i);
    } else if (x(i) <= lo_(i)) {
      st[i] = kLower;
    } else if (x(i) >= hi_(i)) {
      st[i] = kUpper;
    } else {
      st[i] = kFree;
    }
  }
  const double tol = 1e-12 * (1.0 + H_.cwiseAbs().maxCoeff() * f_max_ + g.cwiseAbs().maxCoeff());
  std::array<int, kMaxRotors> idx{};
  RotorMat Hff;
  RotorVec rhs, y;
  Eigen::LLT<RotorMat> llt(n_);
  const int max_iter = 8 * n_ + 8;
  int iter = 0;
  for (; iter < max_iter; ++iter) {
    int m = 0;
    for (int i = 0; i < n_; ++i)
      if (st[i] == kFree) idx[m++] = i;
    double step_norm = 0.0;
    if (m > 0) {
      Hff.resize(m, m);
      rhs.resize(m);
      for (int a = 0; a < m; ++a) {
        double r = -g(idx[a]);
        for (int j = 0; j < n_; ++j)
          if (st[j] != kFree) r -= H_(idx[a], j) * x(j);
        rhs(a) = r;
        for (int b = 0; b < m; ++b) Hff(a, b) = H_(idx[a], idx[b]);
      }
      llt.compute(Hff);
      y = llt.solve(rhs);
      for (int a = 0; a < m; ++a) step_norm = std::max(step_norm, std::abs(y(a) - x(idx[a])));
    }
    if (step_norm <= 1e-12 * f_max_) {
      // Stationary on the free set: release the bound whose multiplier has the wrong sign.
      const RotorVec grad = H_ * x + g;
      int release = -1;
      double worst = tol;
      for (int i = 0; i < n_; ++i) {
        const double v = st[i] == kLower ? -grad(i) : st[i] == kUpper ? grad(i) : 0.0;
        if (v > worst) {
          worst = v;
          release = i;
        }
      }
      if (release < 0) break;
      st[release] = kFree;
      continue;
    }
    double alpha = 1.0;
    int block = -1, side = kFree;
    for (int a = 0; a < m; ++a) {
      const int i = idx[a];
      const double p = y(a) - x(i);
      double t = 1.0;
      int s = kFree;
      if (p < 0.0 && x(i) + p < lo_(i)) {
        t = (lo_(i) - x(i)) / p;
        s = kLower;
      } else if (p > 0.0 && x(i) + p > hi_(i)) {
        t = (hi_(i) - x(i)) / p;
        s = kUpper;
      }
      if (s != kFree && t < alpha) {
        alpha = t;
        block = i;
        side = s;
      }
    }
    for (int a = 0; a < m; ++a) x(idx[a]) += alpha * (y(a) - x(idx[a]));
    if (block >= 0) {
      x(block) = side == kLower ? lo_(block) : hi_(block);
      st[block] = side;
    }
  }
  iterations_ = iter + 1;
  return x.cwiseMax(lo_).cwiseMin(hi_);
}

}  // namespace so3nmpc
