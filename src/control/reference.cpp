#include "so3nmpc/control/reference.hpp"

#include <cmath>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

namespace {

/// d(u/|u|)/dt for u moving at u_dot.
Vec3 normalizedRate(const Vec3& u, const Vec3& u_dot) {
  const double n = u.norm();
  const Vec3 e = u / n;
  return (u_dot - e * e.dot(u_dot)) / n;
}

/// b_j_dot = R_d (omega x e_j); average the two readings of each component (the vee of the
/// skew part of R_d^T R_d_dot).
Vec3 rateFromFrame(const Vec3& b1, const Vec3& b2, const Vec3& b3, const Vec3& b1_dot,
                   const Vec3& b2_dot, const Vec3& b3_dot) {
  return 0.5 * Vec3(b3.dot(b2_dot) - b2.dot(b3_dot), b1.dot(b3_dot) - b3.dot(b1_dot),
                    b2.dot(b1_dot) - b1.dot(b2_dot));
}

}  // namespace

Vec3 desiredBodyRate(const Vec3& T_d, const Vec3& T_d_dot, double psi_d, double psi_dot,
                     double min_thrust) {
  if (!T_d.allFinite() || !T_d_dot.allFinite() || !std::isfinite(psi_d) ||
      !std::isfinite(psi_dot)) {
    return Vec3::Zero();
  }
  // Below min_thrust R_d is level at the heading: it turns about e3 at psi_dot.
  if (T_d.norm() < min_thrust) return Vec3(0.0, 0.0, psi_dot);
  const Vec3 b3 = T_d.normalized();
  const Vec3 b3_dot = normalizedRate(T_d, T_d_dot);
  const Vec3 b1c(std::cos(psi_d), std::sin(psi_d), 0.0);
  const Vec3 b2c(-std::sin(psi_d), std::cos(psi_d), 0.0);
  const Vec3 c = b3.cross(b1c);
  if (c.norm() < 1e-6) {
    // desiredAttitude's degenerate branch: b1 = b2c x b3 / |.|, b2 = b3 x b1.
    const Vec3 u = b2c.cross(b3);
    const Vec3 u_dot = (-psi_dot * b1c).cross(b3) + b2c.cross(b3_dot);
    const Vec3 b1 = u.normalized();
    const Vec3 b1_dot = normalizedRate(u, u_dot);
    const Vec3 b2 = b3.cross(b1);
    const Vec3 b2_dot = b3_dot.cross(b1) + b3.cross(b1_dot);
    return rateFromFrame(b1, b2, b3, b1_dot, b2_dot, b3_dot);
  }
  const Vec3 c_dot = b3_dot.cross(b1c) + b3.cross(psi_dot * b2c);
  const Vec3 b2 = c.normalized();
  const Vec3 b2_dot = normalizedRate(c, c_dot);
  const Vec3 b1 = b2.cross(b3);
  const Vec3 b1_dot = b2_dot.cross(b3) + b2.cross(b3_dot);
  return rateFromFrame(b1, b2, b3, b1_dot, b2_dot, b3_dot);
}

}  // namespace so3nmpc
