#pragma once
// Differential flatness of the multirotor (Mellinger & Kumar 2011): the desired attitude R_d and
// the desired body rate omega_d follow from the thrust vector T_d = m (a + g e3), its rate
// T_d_dot = m j (j: jerk) and the heading psi, psi_dot, for the b1d/b2d construction of
// so3::desiredAttitude. Allocation-free; called by the position loop every step.
//
// Derivation (omega^ = R_d^T R_d_dot, so omega_x = b3.b2_dot = -b2.b3_dot, omega_y = b1.b3_dot,
// omega_z = b2.b1_dot = -b1.b2_dot):
//   b3 = T/|T|                       =>  b3_dot = h_w := (I - b3 b3^T) T_dot / |T|
//                                        = (m/|T|) (j - (b3.j) b3),
//   omega_x = -h_w.b2,  omega_y = h_w.b1   (true for any construction: only b3 moves with T).
// Regular branch, b2 = c/|c|, c = b3 x b1c, b1c = [cos psi, sin psi, 0], b2c = e3 x b1c:
//   b1c lies in span(b1, b3), so |c| = b1c.b1 and b1c x b1 = (b1c.b3) b2; differentiating c with
//   b1c_dot = psi_dot b2c gives
//   omega_z = (psi_dot (b2c.b2) + (b1c.b3) omega_x) / (b1c.b1).
// Degenerate branch (|b3 x b1c| < 1e-6, b1 = (b2c x b3)/|.|), by the same steps:
//   omega_z = (psi_dot (b1c.b1) + (b2c.b3) omega_y) / (b2c.b2).
// Level flight (b3 = e3) reduces both to omega_z = psi_dot; the textbook psi_dot (b3.e3) is the
// first-order approximation of the regular branch for small tilt.
#include "so3nmpc/core/types.hpp"

namespace so3nmpc {

/// R_d and its body rate omega_d (in the desired frame D: R_d^T R_d_dot = omega_d^).
struct FlatAttitude {
  Mat3 R_d = Mat3::Identity();
  Vec3 omega_d = Vec3::Zero();
};

/// R_d = so3::desiredAttitude(T_d, psi_d, min_thrust) and its exact body rate when T_d changes
/// at T_d_dot [N/s] and the heading at psi_dot [rad/s]. Below min_thrust R_d is level and fixed
/// (b3 = e3, as desiredAttitude), so only psi_dot contributes. Non-finite input gives
/// omega_d = 0.
FlatAttitude flatAttitude(const Vec3& T_d_N, const Vec3& T_d_dot_N_s, double psi_d_rad,
                          double psi_dot_rad_s, double min_thrust_N = 1e-6);

/// The same from a flat output: T_d = m (a + g e3), T_d_dot = m j.
FlatAttitude flatAttitudeFromAcceleration(double mass_kg, const Vec3& a_W, const Vec3& j_W,
                                          double psi_d_rad, double psi_dot_rad_s);

}  // namespace so3nmpc
