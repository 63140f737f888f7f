#pragma once
// Rotor (blade-flapping) drag as a position-loop feed-forward. Each rotor drags
// F = -c w_rotor v_perp (v_perp: airspeed in the rotor plane, model/vehicle_params.hpp); near
// hover the sum is linear in the velocity, -(n c w_hover) v_perp, so a reference flown at speed
// needs that much more thrust along it. Both position loops (LQR and Lee) use it.
#include <cmath>

#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc {

/// n c w_hover / m [1/s]; 0 for a vehicle without rotor drag.
inline double linearRotorDragPerMass(const Vehicle& v) {
  const VehicleParams& p = v.params();
  if (!(p.rotor_drag_coefficient > 0.0 && p.thrust_constant > 0.0 && v.rotorCount() > 0)) {
    return 0.0;
  }
  const double w_hover = std::sqrt(v.mass() * kGravity / v.rotorCount() / p.thrust_constant);
  return v.rotorCount() * p.rotor_drag_coefficient * w_hover / v.mass();
}

/// The acceleration that cancels the drag of flying at v_ref with the thrust axis b3 [m/s^2].
inline Vec3 rotorDragFeedForward(double drag_per_mass, const Vec3& v_ref_W, const Vec3& b3_W) {
  return drag_per_mass * (v_ref_W - b3_W * b3_W.dot(v_ref_W));
}

}  // namespace so3nmpc
