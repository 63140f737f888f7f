#pragma once
// Rotational dynamics of the paper's eqs. (2c)-(2d) on the 12-element state X = [b1 b2 b3 omega]:
//   R_dot = R omega^,   J omega_dot = M(f) - omega x J omega,   M(f) = moment rows of allocation.
// Header-only and allocation-free: called inside the integrator's hot loop.
#include <Eigen/Geometry>  // cross()

#include "so3nmpc/core/types.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc {

/// X = [vec(R) (columns b1, b2, b3); omega_B].
inline Vec12 packAttitude(const Mat3& R_WB, const Vec3& omega_B) {
  Vec12 x;
  x.head<9>() = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(R_WB.data());
  x.tail<3>() = omega_B;
  return x;
}
inline Mat3 attitudeOf(const Vec12& x) { return Eigen::Map<const Mat3>(x.data()); }
inline Vec3 rateOf(const Vec12& x) { return x.tail<3>(); }

/// omega_dot = J^-1 (M - omega x J omega).
inline Vec3 angularAcceleration(const Vehicle& v, const Vec3& omega_B, const Vec3& moment_B) {
  return v.inertiaInverse() * (moment_B - omega_B.cross(v.inertia() * omega_B));
}

/// d omega_dot / d omega = J^-1 ((J omega)^ - omega^ J).
inline Mat3 angularAccelerationRateJacobian(const Vehicle& v, const Vec3& omega_B) {
  return v.inertiaInverse() * (so3::hat(v.inertia() * omega_B) - so3::hat(omega_B) * v.inertia());
}

/// Continuous-time X_dot and, when requested, its Jacobians in the 12-element embedding.
inline void attitudeDynamics(const Vehicle& v, const Vec12& x, const RotorVec& f, Vec12* xdot,
                             Mat12* dfdx = nullptr, Mat12xU* dfdu = nullptr) {
  const Mat3 R = attitudeOf(x);
  const Vec3 w = rateOf(x);
  const Mat3 W = so3::hat(w);
  if (xdot) {
    const Mat3 Rdot = R * W;
    xdot->head<9>() = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(Rdot.data());
    xdot->tail<3>() = angularAcceleration(v, w, v.allocation().bottomRows<3>() * f);
  }
  if (dfdx) {
    dfdx->setZero();
    // Column j of R W is R (W e_j) = sum_i W(i,j) b_i, so d b_j_dot / d b_i = W(i,j) I.
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) dfdx->block<3, 3>(3 * j, 3 * i).diagonal().setConstant(W(i, j));
    // d (R W e_j) / d omega = d (R (omega x e_j)) / d omega = -R hat(e_j).
    for (int j = 0; j < 3; ++j) dfdx->block<3, 3>(3 * j, 9) = -R * so3::hat(Vec3::Unit(j));
    dfdx->block<3, 3>(9, 9) = angularAccelerationRateJacobian(v, w);
  }
  if (dfdu) {
    dfdu->setZero(12, v.rotorCount());
    dfdu->bottomRows<3>() = v.inertiaInverse() * v.allocation().bottomRows<3>();
  }
}

}  // namespace so3nmpc
