#pragma once
// Forces and moments on the truth vehicle, and one Lie-group Runge-Kutta step of its motion.
//
//   p_dot = v,  v_dot = (R F_B + F_ext_W) / m - g e3,  R_dot = R omega^,
//   J omega_dot = M_B + tau_ext_B - omega x J omega,
// with F_B = sum f_i e3 + rotor drag + linear drag and M_B from the allocation geometry
// (thrust lever arms and rotor drag torque) plus the drag forces' lever arms.
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/sim/plant_settings.hpp"

namespace so3nmpc {

/// The rigid-body part of the plant state.
struct RigidBodyState {
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Mat3 R_WB = Mat3::Identity();
  Vec3 omega_B = Vec3::Zero();
};

/// A force (world frame) and torque (body frame) applied from outside, held over a step.
struct ExternalWrench {
  Vec3 force_W = Vec3::Zero();
  Vec3 torque_B = Vec3::Zero();
};

/// The continuous-time truth model; const once built.
class RigidBodyModel {
 public:
  RigidBodyModel(const Vehicle& vehicle, const AeroSettings& aero);

  /// Translational and rotational accelerations for delivered rotor thrusts `f_N`.
  void accelerations(const Mat3& R_WB, const Vec3& v_W, const Vec3& omega_B, const RotorVec& f_N,
                     const ExternalWrench& ext, Vec3* a_W, Vec3* alpha_B) const;

  /// One step of length h of the Runge-Kutta-Munthe-Kaas method of order 4: classical RK4 in
  /// the coordinates R = R0 exp(theta^) with theta_dot = Jr(theta)^-1 omega, so every stage
  /// and the result are products of rotations (R stays on SO(3) to rounding, no projection).
  /// Thrusts are given at the start, middle and end of the step.
  void step(RigidBodyState* x, const RotorVec& f0, const RotorVec& f_half, const RotorVec& f1,
            const ExternalWrench& ext, double h) const;

  const Vehicle& vehicle() const { return vehicle_; }

 private:
  Vehicle vehicle_;
  AeroSettings aero_;
  Mat3xU moment_alloc_;
  int n_;
};

}  // namespace so3nmpc
