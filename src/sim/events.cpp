#include "so3nmpc/sim/events.hpp"

#include <cmath>
#include <sstream>

#include "so3nmpc/lie/so3.hpp"

namespace so3nmpc {

PlantEvent PlantEvent::rotorFailure(double t_s, int rotor, double efficiency) {
  PlantEvent e;
  e.type = Type::kRotorFailure;
  e.t_s = t_s;
  e.rotor = rotor;
  e.efficiency = efficiency;
  return e;
}

PlantEvent PlantEvent::impulse(double t_s, const Vec3& force_W, const Vec3& torque_B,
                               double duration_s) {
  PlantEvent e;
  e.type = Type::kImpulse;
  e.t_s = t_s;
  e.force_W = force_W;
  e.torque_B = torque_B;
  e.duration_s = duration_s;
  return e;
}

PlantEvent PlantEvent::setAttitude(double t_s, const Mat3& R_WB, const Vec3& omega_B) {
  PlantEvent e;
  e.type = Type::kSetAttitude;
  e.t_s = t_s;
  e.R_WB = R_WB;
  e.omega_B = omega_B;
  return e;
}

std::string validate(const std::vector<PlantEvent>& events, int rotor_count) {
  for (std::size_t k = 0; k < events.size(); ++k) {
    const PlantEvent& ev = events[k];
    std::ostringstream e;
    e << "events[" << k << "].";
    if (!(std::isfinite(ev.t_s) && ev.t_s >= 0.0)) {
      e << "t_s must be >= 0, got " << ev.t_s;
      return e.str();
    }
    switch (ev.type) {
      case PlantEvent::Type::kRotorFailure:
        if (ev.rotor < 0 || ev.rotor >= rotor_count) {
          e << "rotor must be in [0, " << rotor_count - 1 << "], got " << ev.rotor;
          return e.str();
        }
        if (!(std::isfinite(ev.efficiency) && ev.efficiency >= 0.0 && ev.efficiency <= 1.0)) {
          e << "efficiency must be in [0, 1], got " << ev.efficiency;
          return e.str();
        }
        break;
      case PlantEvent::Type::kImpulse:
        if (!(std::isfinite(ev.duration_s) && ev.duration_s > 0.0)) {
          e << "duration_s must be > 0, got " << ev.duration_s;
          return e.str();
        }
        if (!ev.force_W.allFinite() || !ev.torque_B.allFinite()) {
          e << "force_W/torque_B must be finite";
          return e.str();
        }
        break;
      case PlantEvent::Type::kSetAttitude:
        if (!so3::isRotation(ev.R_WB, 1e-9)) {
          e << "R_WB is not a rotation (orthonormality error "
            << so3::orthonormalityError(ev.R_WB) << ")";
          return e.str();
        }
        if (!ev.omega_B.allFinite()) {
          e << "omega_B must be finite";
          return e.str();
        }
        break;
    }
  }
  return {};
}

}  // namespace so3nmpc
