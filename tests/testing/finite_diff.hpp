#pragma once
// Numerical Jacobians by central differences, the reference every analytic derivative in the
// project is tested against.
//
// Four shapes cover what the library differentiates:
//   jacobian(f, x)            f: R^n -> R^m                     d f / d x
//   jacobianRight(g, R)       g: SO(3) -> R^m                   d g(R exp(d^)) / d d  at d = 0
//   jacobianToSO3(G, x)       G: R^n -> SO(3)                   d log(G(x)^T G(x + d)) / d d
//   jacobianSO3ToSO3(G, R)    G: SO(3) -> SO(3)                 d log(G(R)^T G(R exp(d^))) / d d
// Rotations are perturbed on the right in the body tangent space and mapped back onto the
// manifold with exp/log, matching the library's convention R <- R exp(delta^); a Euclidean
// difference of rotation matrices would not be a tangent vector.
//
// `f` may return any Eigen column vector (fixed or dynamic size). The helpers return
// Eigen::MatrixXd and allocate: call them outside an AllocationGuard scope.
#include <Eigen/Core>
#include <algorithm>

#include "so3nmpc/core/types.hpp"
#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc::testing {

/// Default step: central differences have O(h^2) truncation and O(eps/h) round-off error;
/// 1e-6 keeps both near 1e-10 for the well-scaled functions of this project.
inline constexpr double kFiniteDiffStep = 1e-6;

/// d f / d x at x for f: R^n -> R^m (central differences).
template <class F, class Derived>
Eigen::MatrixXd jacobian(const F& f, const Eigen::MatrixBase<Derived>& x,
                         double h = kFiniteDiffStep) {
  const Eigen::VectorXd x0 = x;
  const Eigen::VectorXd f0 = f(x0);
  Eigen::MatrixXd J(f0.size(), x0.size());
  for (Eigen::Index i = 0; i < x0.size(); ++i) {
    Eigen::VectorXd xp = x0, xm = x0;
    xp(i) += h;
    xm(i) -= h;
    const Eigen::VectorXd fp = f(xp), fm = f(xm);
    J.col(i) = (fp - fm) / (2.0 * h);
  }
  return J;
}

/// d g(R exp(d^)) / d d at d = 0 for g: SO(3) -> R^m (m x 3).
template <class G>
Eigen::MatrixXd jacobianRight(const G& g, const Mat3& R, double h = kFiniteDiffStep) {
  const Eigen::VectorXd g0 = g(R);
  Eigen::MatrixXd J(g0.size(), 3);
  for (int i = 0; i < 3; ++i) {
    const Vec3 d = h * Vec3::Unit(i);
    const Eigen::VectorXd gp = g(Mat3(R * so3::exp(d)));
    const Eigen::VectorXd gm = g(Mat3(R * so3::exp(-d)));
    J.col(i) = (gp - gm) / (2.0 * h);
  }
  return J;
}

/// d log(G(x)^T G(x + d)) / d d at d = 0 for G: R^n -> SO(3) (3 x n): the body-frame
/// (right) tangent of the output per unit input.
template <class G, class Derived>
Eigen::MatrixXd jacobianToSO3(const G& rot, const Eigen::MatrixBase<Derived>& x,
                              double h = kFiniteDiffStep) {
  const Eigen::VectorXd x0 = x;
  const Mat3 R0T = Mat3(rot(x0)).transpose();
  Eigen::MatrixXd J(3, x0.size());
  for (Eigen::Index i = 0; i < x0.size(); ++i) {
    Eigen::VectorXd xp = x0, xm = x0;
    xp(i) += h;
    xm(i) -= h;
    const Vec3 lp = so3::log(R0T * Mat3(rot(xp)));
    const Vec3 lm = so3::log(R0T * Mat3(rot(xm)));
    J.col(i) = (lp - lm) / (2.0 * h);
  }
  return J;
}

/// d log(G(R)^T G(R exp(d^))) / d d at d = 0 for G: SO(3) -> SO(3) (3 x 3).
template <class G>
Eigen::MatrixXd jacobianSO3ToSO3(const G& rot, const Mat3& R, double h = kFiniteDiffStep) {
  const Mat3 R0T = Mat3(rot(R)).transpose();
  Eigen::MatrixXd J(3, 3);
  for (int i = 0; i < 3; ++i) {
    const Vec3 d = h * Vec3::Unit(i);
    const Vec3 lp = so3::log(R0T * Mat3(rot(Mat3(R * so3::exp(d)))));
    const Vec3 lm = so3::log(R0T * Mat3(rot(Mat3(R * so3::exp(-d)))));
    J.col(i) = (lp - lm) / (2.0 * h);
  }
  return J;
}

/// max|A - B| / max(1, max|B|): an absolute error for small entries, relative for large ones.
template <class DA, class DB>
double scaledMaxError(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DB>& B) {
  const double scale = std::max(1.0, B.cwiseAbs().maxCoeff());
  return (A - B).cwiseAbs().maxCoeff() / scale;
}

}  // namespace so3nmpc::testing
