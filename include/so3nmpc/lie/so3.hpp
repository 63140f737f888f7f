#pragma once
// The rotation group SO(3): hat/vee, exponential and logarithm (with their Jacobians),
// projection of a near-rotation, and the attitude errors of Lee, Leok & McClamroch used by
// the paper's cost. Perturbations are on the right, R <- R * exp(delta^), delta in body frame.
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "so3nmpc/core/types.hpp"

namespace so3nmpc::so3 {

/// Skew-symmetric matrix with hat(a) * b = a x b.
inline Mat3 hat(const Vec3& a) {
  Mat3 S;
  S << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return S;
}

/// Inverse of hat, reading the skew-symmetric part of S (S need not be exactly skew).
inline Vec3 vee(const Mat3& S) {
  return Vec3(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1)) * 0.5;
}

/// exp(phi^) by Rodrigues' formula; Taylor coefficients below theta = 1e-4 keep it exact to eps.
inline Mat3 exp(const Vec3& phi) {
  const double t2 = phi.squaredNorm();
  double a, b;  // a = sin t / t, b = (1 - cos t) / t^2
  if (t2 < 1e-8) {
    a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
    b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
  } else {
    const double t = std::sqrt(t2);
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  const Mat3 K = hat(phi);
  return Mat3::Identity() + a * K + b * K * K;
}

/// Geodesic angle of R from the identity, in [0, pi]; robust near 0 and pi.
inline double angle(const Mat3& R) {
  // atan2 of |sin| and cos avoids acos's loss of precision at both ends.
  const double s = vee(R).norm();  // |sin t|
  const double c = 0.5 * (R.trace() - 1.0);
  return std::atan2(s, c);
}

/// log(R)^vee, the rotation vector with norm in [0, pi]. At exactly pi the axis sign is
/// chosen with a non-negative largest component (either sign is a valid logarithm).
inline Vec3 log(const Mat3& R) {
  const Vec3 w = vee(R);  // = sin(t) * axis (vee reads the skew part)
  const double s = w.norm();
  const double c = 0.5 * (R.trace() - 1.0);
  const double t = std::atan2(s, c);
  if (t < 1e-4) {
    // t / sin t = 1 + t^2/6 + 7 t^4/360
    return w * (1.0 + t * t / 6.0 + 7.0 * t * t * t * t / 360.0);
  }
  // Below pi/2 the skew part w = sin(t) a carries the axis to full precision. Beyond, its
  // relative error grows like eps / sin(t) (1e-12 at pi - 1e-4), so the axis is read from the
  // symmetric part B = (R + R^T)/2 - cos(t) I = (1 - cos t) a a^T, whose best column is
  // accurate to a few eps for every t >= pi/2; w then only supplies the sign.
  if (c >= 0.0) return w * (t / s);
  const Mat3 B = 0.5 * (R + R.transpose()) - c * Mat3::Identity();
  int k = 0;
  B.diagonal().maxCoeff(&k);
  Vec3 axis = B.col(k) / std::sqrt(std::max(B(k, k) * (1.0 - c), 1e-300));
  axis.normalize();
  // Resolve the sign from the antisymmetric part when it carries information.
  if (s > 1e-12) {
    if (axis.dot(w) < 0.0) axis = -axis;
  } else if (axis(k) < 0.0) {
    axis = -axis;
  }
  return axis * t;
}

/// Right Jacobian: exp(phi + d) ~= exp(phi) * exp(Jr(phi) d).
inline Mat3 rightJacobian(const Vec3& phi) {
  const double t2 = phi.squaredNorm();
  double b, c;  // b = (1 - cos t)/t^2, c = (t - sin t)/t^3
  if (t2 < 1e-8) {
    b = 0.5 - t2 / 24.0;
    c = 1.0 / 6.0 - t2 / 120.0;
  } else {
    const double t = std::sqrt(t2);
    // 1 - cos t = 2 sin^2(t/2) without cancellation: b multiplies K (size t) here, so the
    // naive form's relative error eps/t^2 would cost eps/t absolute (2e-12 at t = 1e-4).
    const double h = std::sin(0.5 * t) / t;
    b = 2.0 * h * h;
    c = (t - std::sin(t)) / (t2 * t);
  }
  const Mat3 K = hat(phi);
  return Mat3::Identity() - b * K + c * K * K;
}

/// Inverse of the right Jacobian: log(R * exp(d)) ~= log(R) + JrInv(log R) d. Singular at pi.
inline Mat3 rightJacobianInverse(const Vec3& phi) {
  const double t2 = phi.squaredNorm();
  double d;  // d = 1/t^2 - (1 + cos t) / (2 t sin t)
  if (t2 < 1e-8) {
    d = 1.0 / 12.0 + t2 / 720.0;
  } else {
    const double t = std::sqrt(t2);
    d = 1.0 / t2 - (1.0 + std::cos(t)) / (2.0 * t * std::sin(t));
  }
  const Mat3 K = hat(phi);
  return Mat3::Identity() + 0.5 * K + d * K * K;
}

/// Closest rotation in the Frobenius norm (polar factor); reflections are flipped.
inline Mat3 project(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0.0) U.col(2) = -U.col(2);
  return U * V.transpose();
}

/// Largest entry of |R^T R - I|: zero for a rotation.
inline double orthonormalityError(const Mat3& R) {
  return (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
}

/// True when R is finite, orthonormal to `tol` and right-handed.
inline bool isRotation(const Mat3& R, double tol = 1e-6) {
  return R.allFinite() && orthonormalityError(R) <= tol && R.determinant() > 0.0;
}

/// The paper's attitude error e_R = 1/2 (R_d^T R - R^T R_d)^vee. Its norm is sin(angle).
inline Vec3 attitudeError(const Mat3& R, const Mat3& R_d) {
  const Mat3 E = R_d.transpose() * R;
  return Vec3(E(2, 1) - E(1, 2), E(0, 2) - E(2, 0), E(1, 0) - E(0, 1)) * 0.5;
}

/// d e_R / d delta for R <- R exp(delta^): 1/2 (tr(R^T R_d) I - R^T R_d).
inline Mat3 attitudeErrorJacobian(const Mat3& R, const Mat3& R_d) {
  const Mat3 C = R.transpose() * R_d;
  return 0.5 * (C.trace() * Mat3::Identity() - C);
}

/// The paper's rate error e_omega = omega - R^T R_d omega_d (both rates in their body frames).
inline Vec3 rateError(const Mat3& R, const Vec3& omega_B, const Mat3& R_d, const Vec3& omega_d) {
  return omega_B - R.transpose() * (R_d * omega_d);
}

/// d e_omega / d delta for R <- R exp(delta^): -(R^T R_d omega_d)^.
inline Mat3 rateErrorJacobian(const Mat3& R, const Mat3& R_d, const Vec3& omega_d) {
  return -hat(R.transpose() * (R_d * omega_d));
}

/// Desired attitude from a thrust vector T_d (world) and heading psi_d.
///
/// b3d = T_d/|T_d|; b2d = b3d x b1c / |.| with b1c = [cos psi, sin psi, 0]; b1d = b2d x b3d.
/// Degenerate cases, chosen so the result is always a rotation and continuous where it can be:
///  - |T_d| < min_thrust or |T_d| not finite: b3d = e3 (level; a free-fall command carries no
///    attitude information). A non-finite psi_d is not caught: check inputs before calling;
///  - b3d nearly parallel to b1c (|b3d x b1c| < 1e-6): b1c is replaced by
///    b2c = [-sin psi, cos psi, 0] and b1d = b2c x b3d / |.|, b2d = b3d x b1d, which keeps the
///    heading's side axis instead.
inline Mat3 desiredAttitude(const Vec3& T_d, double psi_d, double min_thrust = 1e-6) {
  Vec3 b3 = Vec3::UnitZ();
  const double n = T_d.norm();
  if (std::isfinite(n) && n >= min_thrust) b3 = T_d / n;
  const Vec3 b1c(std::cos(psi_d), std::sin(psi_d), 0.0);
  Vec3 b2 = b3.cross(b1c);
  Vec3 b1;
  if (b2.norm() < 1e-6) {
    const Vec3 b2c(-std::sin(psi_d), std::cos(psi_d), 0.0);
    b1 = b2c.cross(b3).normalized();
    b2 = b3.cross(b1);
  } else {
    b2.normalize();
    b1 = b2.cross(b3);
  }
  Mat3 R;
  R.col(0) = b1;
  R.col(1) = b2;
  R.col(2) = b3;
  return R;
}

/// Heading of a rotation: the angle of b1 projected on the world xy-plane (yaw of ZYX angles).
inline double heading(const Mat3& R) { return std::atan2(R(1, 0), R(0, 0)); }

/// Wraps an angle to (-pi, pi].
inline double wrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

}  // namespace so3nmpc::so3
