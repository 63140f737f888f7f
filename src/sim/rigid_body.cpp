#include "so3nmpc/sim/rigid_body.hpp"

#include <algorithm>
#include <cmath>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

RigidBodyModel::RigidBodyModel(const Vehicle& vehicle, const AeroSettings& aero)
    : vehicle_(vehicle), aero_(aero), moment_alloc_(vehicle.momentAllocation()),
      n_(vehicle.rotorCount()) {}

void RigidBodyModel::accelerations(const Mat3& R_WB, const Vec3& v_W, const Vec3& omega_B,
                                   const RotorVec& f_N, const ExternalWrench& ext, Vec3* a_W,
                                   Vec3* alpha_B) const {
  const VehicleParams& p = vehicle_.params();
  Vec3 F_B(0.0, 0.0, f_N.sum());
  Vec3 M_B = moment_alloc_ * f_N;
  const Vec3 v_air_B = R_WB.transpose() * (v_W - aero_.wind_W);
  if (aero_.rotor_drag && p.rotor_drag_coefficient > 0.0) {
    for (int i = 0; i < n_; ++i) {
      const Vec3& r = p.rotors[static_cast<std::size_t>(i)].position_B;
      // Rotor speed from the thrust the rotor delivers: a lost propeller drags nothing.
      const double w_rotor = std::sqrt(std::max(f_N(i), 0.0) / p.thrust_constant);
      const Vec3 v_hub = v_air_B + omega_B.cross(r);
      const Vec3 drag(-p.rotor_drag_coefficient * w_rotor * v_hub.x(),
                      -p.rotor_drag_coefficient * w_rotor * v_hub.y(), 0.0);
      F_B += drag;
      M_B += r.cross(drag);
    }
  }
  F_B -= aero_.linear_drag_N_s_m.cwiseProduct(v_air_B);
  *a_W = (R_WB * F_B + ext.force_W) / vehicle_.mass() - Vec3(0.0, 0.0, kGravity);
  *alpha_B = vehicle_.inertiaInverse() *
             (M_B + ext.torque_B - omega_B.cross(vehicle_.inertia() * omega_B));
}

void RigidBodyModel::step(RigidBodyState* x, const RotorVec& f0, const RotorVec& f_half,
                          const RotorVec& f1, const ExternalWrench& ext, double h) const {
  const Mat3 R0 = x->R_WB;
  const Vec3 p0 = x->p_W, v0 = x->v_W, w0 = x->omega_B;

  // Stage 1 at theta = 0, where Jr^-1 = I.
  Vec3 a1, al1;
  accelerations(R0, v0, w0, f0, ext, &a1, &al1);
  const Vec3 th1 = w0;
  const Vec3& pd1 = v0;

  // Stage 2.
  const Vec3 theta2 = 0.5 * h * th1;
  const Mat3 R2 = R0 * so3::exp(theta2);
  const Vec3 v2 = v0 + 0.5 * h * a1, w2 = w0 + 0.5 * h * al1;
  Vec3 a2, al2;
  accelerations(R2, v2, w2, f_half, ext, &a2, &al2);
  const Vec3 th2 = so3::rightJacobianInverse(theta2) * w2;

  // Stage 3.
  const Vec3 theta3 = 0.5 * h * th2;
  const Mat3 R3 = R0 * so3::exp(theta3);
  const Vec3 v3 = v0 + 0.5 * h * a2, w3 = w0 + 0.5 * h * al2;
  Vec3 a3, al3;
  accelerations(R3, v3, w3, f_half, ext, &a3, &al3);
  const Vec3 th3 = so3::rightJacobianInverse(theta3) * w3;

  // Stage 4.
  const Vec3 theta4 = h * th3;
  const Mat3 R4 = R0 * so3::exp(theta4);
  const Vec3 v4 = v0 + h * a3, w4 = w0 + h * al3;
  Vec3 a4, al4;
  accelerations(R4, v4, w4, f1, ext, &a4, &al4);
  const Vec3 th4 = so3::rightJacobianInverse(theta4) * w4;

  const double s = h / 6.0;
  x->p_W = p0 + s * (pd1 + 2.0 * v2 + 2.0 * v3 + v4);
  x->v_W = v0 + s * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
  x->omega_B = w0 + s * (al1 + 2.0 * al2 + 2.0 * al3 + al4);
  x->R_WB = R0 * so3::exp(s * (th1 + 2.0 * th2 + 2.0 * th3 + th4));
}

}  // namespace so3nmpc
