#pragma once
// The truth state of the simulated vehicle: rigid body plus the rotors' actual thrusts.
#include "so3nmpc/core/types.hpp"

namespace so3nmpc {

/// Full truth state of the plant. Only the simulator writes it; controllers see StateEstimate.
struct PlantState {
  Vec3 p_W = Vec3::Zero();          ///< position of the centre of mass [m]
  Vec3 v_W = Vec3::Zero();          ///< velocity [m/s]
  Mat3 R_WB = Mat3::Identity();     ///< attitude, body to world
  Vec3 omega_B = Vec3::Zero();      ///< body rate [rad/s]
  /// Thrust each rotor delivers [N] (motor state times rotor efficiency). Empty in an initial
  /// state means "every rotor at the equal-thrust hover value".
  RotorVec rotor_thrust_N;
};

/// A hovering initial state at `p_W`, level, at rest, rotors at hover thrust (filled at reset).
inline PlantState hoverState(const Vec3& p_W) {
  PlantState s;
  s.p_W = p_W;
  return s;
}

}  // namespace so3nmpc
