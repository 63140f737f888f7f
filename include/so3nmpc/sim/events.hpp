#pragma once
// Things that happen to the plant at given times: rotor failures, impulses, state resets.
#include <string>
#include <vector>

#include "so3nmpc/core/types.hpp"

namespace so3nmpc {

/// One entry of the plant's event timeline. Build with the named constructors.
struct PlantEvent {
  enum class Type {
    kRotorFailure,  ///< rotor `rotor` keeps only `efficiency` of its thrust from t on
    kImpulse,       ///< force_W and torque_B act during [t, t + duration)
    kSetAttitude,   ///< R_WB and omega_B are overwritten at t (position, velocity kept)
  };

  Type type = Type::kImpulse;
  double t_s = 0.0;
  int rotor = 0;
  double efficiency = 0.0;  ///< in [0, 1]; 0 = the rotor delivers nothing
  Vec3 force_W = Vec3::Zero();
  Vec3 torque_B = Vec3::Zero();
  double duration_s = 0.0;
  Mat3 R_WB = Mat3::Identity();
  Vec3 omega_B = Vec3::Zero();

  static PlantEvent rotorFailure(double t_s, int rotor, double efficiency = 0.0);
  static PlantEvent impulse(double t_s, const Vec3& force_W, const Vec3& torque_B,
                            double duration_s);
  static PlantEvent setAttitude(double t_s, const Mat3& R_WB, const Vec3& omega_B);
};

/// Empty if every event is usable for a vehicle with `rotor_count` rotors; otherwise a message
/// naming the event index, the field and the value.
std::string validate(const std::vector<PlantEvent>& events, int rotor_count);

}  // namespace so3nmpc
