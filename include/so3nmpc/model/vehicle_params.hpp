#pragma once
// Physical parameters of a multirotor: the one immutable description every module reads.
#include <string>
#include <vector>

#include "so3nmpc/core/types.hpp"

namespace so3nmpc {

/// Spin direction seen from above (looking down -b3). A CCW rotor's drag torque on the body
/// is clockwise, i.e. -k_m f about b3; a CW rotor's is +k_m f.
enum class Spin { kCcw = 1, kCw = -1 };

struct RotorParams {
  Vec3 position_B = Vec3::Zero();  ///< rotor hub in body frame [m]; thrust acts along +b3
  Spin spin = Spin::kCcw;
};

struct VehicleParams {
  std::string name = "unnamed";
  double mass_kg = 0.0;
  Mat3 inertia_kgm2 = Mat3::Zero();  ///< about the centre of mass, in B
  std::vector<RotorParams> rotors;   ///< setup-time only; the hot path uses fixed-size copies
  double thrust_constant = 0.0;      ///< k_n: f = k_n * w^2 [N/(rad/s)^2]
  double moment_constant_m = 0.0;    ///< k_m: rotor drag torque = k_m * f [m]
  double f_min_N = 0.0;              ///< lowest thrust a running rotor can give
  double f_max_N = 0.0;
  Vec3 omega_max_rad_s = Vec3::Zero();  ///< body-rate limits per axis (gyro range)
  double motor_tau_up_s = 0.0;          ///< first-order rotor thrust lag when spinning up
  double motor_tau_down_s = 0.0;        ///< ... and when spinning down
  double rotor_drag_coefficient = 0.0;  ///< per rotor: F = -c * w_rotor * v_perp [N s/m / (rad/s)]

  int rotorCount() const { return static_cast<int>(rotors.size()); }
};

/// Builds rotors on a circle: angles from +b1 towards +b2 [rad], one spin each.
std::vector<RotorParams> circularRotors(double arm_m, const std::vector<double>& angles_rad,
                                        const std::vector<Spin>& spins);

/// The paper's AscTec Firefly (hexacopter, rotors at +-30, +-90, +-150 deg, alternating spin).
VehicleParams fireflyParams();

/// Empty string if `p` is a usable vehicle; otherwise a message naming the bad field and value.
std::string validate(const VehicleParams& p);

}  // namespace so3nmpc
