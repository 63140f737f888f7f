#pragma once
// Typed settings of the simulated plant: step size, aerodynamics, sensor noise and delay.
#include <cstdint>
#include <string>

#include "so3nmpc/core/types.hpp"

namespace so3nmpc {

/// Standard deviations of the Gaussian noise added to the state estimate (0 = none).
struct NoiseSettings {
  double position_std_m = 0.0;
  double velocity_std_m_s = 0.0;
  double attitude_std_rad = 0.0;  ///< per axis of n in R_WB exp(n^)
  double rate_std_rad_s = 0.0;

  bool any() const {
    return position_std_m > 0.0 || velocity_std_m_s > 0.0 || attitude_std_rad > 0.0 ||
           rate_std_rad_s > 0.0;
  }
  /// The levels `--noise` turns on: a good motion-capture-aided estimator
  /// (5 mm, 1 cm/s, 0.3 deg, 0.01 rad/s).
  static NoiseSettings typical() { return {0.005, 0.01, 0.005, 0.01}; }
};

/// What the controller's state estimate is made of.
struct SensorSettings {
  NoiseSettings noise;
  /// Measurement delay [s], rounded to a whole number of plant steps.
  double delay_s = 0.0;
};

/// Aerodynamic effects of the truth model.
struct AeroSettings {
  /// RotorS-style rotor drag: per rotor F_B = -c * w_rotor * v_perp at the hub.
  bool rotor_drag = true;
  /// Linear drag on the body, F_B = -diag(d) v_air_B [N s/m] per body axis.
  Vec3 linear_drag_N_s_m = Vec3::Zero();
  /// Constant wind [m/s]; the air velocity is v_W - wind_W.
  Vec3 wind_W = Vec3::Zero();
};

struct PlantSettings {
  /// Fixed integration step [s]; must be in (0, 1e-3] (at least 1 kHz).
  double dt_s = 1e-3;
  /// First-order rotor lag with the vehicle's up/down time constants; off = ideal rotors.
  bool motor_dynamics = true;
  AeroSettings aero;
  SensorSettings sensor;
  /// Seeds the sensor noise (std::mt19937_64); same seed, same run.
  std::uint64_t seed = 1;
};

/// Empty if `s` is usable; otherwise a message naming the bad field and its value.
std::string validate(const PlantSettings& s);

}  // namespace so3nmpc
