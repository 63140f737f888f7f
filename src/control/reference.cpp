#include "so3nmpc/control/reference.hpp"

#include <cmath>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

Vec3 desiredBodyRate(const Vec3& T_d, const Vec3& T_d_dot, double psi_d, double psi_dot,
                     double min_thrust) {
  const double n = T_d.norm();
  if (!(std::isfinite(n) && n >= min_thrust) || !T_d_dot.allFinite()) return Vec3::Zero();
  const Vec3 b3 = T_d / n;
  const Vec3 b3_dot = (T_d_dot - b3 * b3.dot(T_d_dot)) / n;
  const Vec3 b1c(std::cos(psi_d), std::sin(psi_d), 0.0);
  const Vec3 b1c_dot = psi_dot * Vec3(-std::sin(psi_d), std::cos(psi_d), 0.0);
  const Vec3 c = b3.cross(b1c);
  const double cn = c.norm();
  if (cn < 1e-6) {
    // b3 along the heading vector: R_d keeps its side axis; only b3's motion is defined.
    const Mat3 R_d = so3::desiredAttitude(T_d, psi_d, min_thrust);
    // b3_dot = R_d (omega x e3) = omega_y b1 - omega_x b2.
    return Vec3(-R_d.col(1).dot(b3_dot), R_d.col(0).dot(b3_dot), psi_dot * b3.z());
  }
  const Vec3 b2 = c / cn;
  const Vec3 c_dot = b3_dot.cross(b1c) + b3.cross(b1c_dot);
  const Vec3 b2_dot = (c_dot - b2 * b2.dot(c_dot)) / cn;
  const Vec3 b1 = b2.cross(b3);
  const Vec3 b1_dot = b2_dot.cross(b3) + b2.cross(b3_dot);
  // b_j_dot = R_d (omega x e_j); average the two readings of each component (the vee of
  // the skew part of R_d^T R_d_dot).
  return 0.5 * Vec3(b3.dot(b2_dot) - b2.dot(b3_dot), b1.dot(b3_dot) - b3.dot(b1_dot),
                    b2.dot(b1_dot) - b1.dot(b2_dot));
}

}  // namespace so3nmpc
