#include "so3nmpc/control/flatness.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

FlatAttitude flatAttitude(const Vec3& T_d_N, const Vec3& T_d_dot_N_s, double psi_d_rad,
                          double psi_dot_rad_s, double min_thrust_N) {
  FlatAttitude out;
  if (!std::isfinite(psi_d_rad)) return out;
  out.R_d = so3::desiredAttitude(T_d_N, psi_d_rad, min_thrust_N);
  if (!T_d_dot_N_s.allFinite() || !std::isfinite(psi_dot_rad_s)) return out;
  const Vec3 b1 = out.R_d.col(0), b2 = out.R_d.col(1), b3 = out.R_d.col(2);
  const double n = T_d_N.norm();
  // The same test desiredAttitude uses to fall back to a level attitude.
  const bool thrust_defined = std::isfinite(n) && n >= min_thrust_N;
  const Vec3 h_w = thrust_defined
                       ? Vec3((T_d_dot_N_s - b3 * b3.dot(T_d_dot_N_s)) / n)
                       : Vec3::Zero();
  const double wx = -h_w.dot(b2);
  const double wy = h_w.dot(b1);
  const Vec3 b1c(std::cos(psi_d_rad), std::sin(psi_d_rad), 0.0);
  const Vec3 b2c(-std::sin(psi_d_rad), std::cos(psi_d_rad), 0.0);
  double wz;
  // desiredAttitude's branch test, on the same b3.
  if (b3.cross(b1c).norm() >= 1e-6) {
    wz = (psi_dot_rad_s * b2c.dot(b2) + b1c.dot(b3) * wx) / b1c.dot(b1);
  } else {
    wz = (psi_dot_rad_s * b1c.dot(b1) + b2c.dot(b3) * wy) / b2c.dot(b2);
  }
  out.omega_d = Vec3(wx, wy, wz);
  return out;
}

FlatAttitude flatAttitudeFromAcceleration(double mass_kg, const Vec3& a_W, const Vec3& j_W,
                                          double psi_d_rad, double psi_dot_rad_s) {
  const Vec3 T = mass_kg * (a_W + kGravity * Vec3::UnitZ());
  return flatAttitude(T, mass_kg * j_W, psi_d_rad, psi_dot_rad_s);
}

}  // namespace so3nmpc
