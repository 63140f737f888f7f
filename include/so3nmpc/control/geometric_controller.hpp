#pragma once
// The geometric tracking controller on SE(3) of Lee, Leok & McClamroch (CDC 2010), as a
// cascade: a position loop giving the thrust vector, R_d and omega_d, and an attitude loop
//   M = -K_R e_R - K_w e_w + w x J w - J (w^ R^T R_d w_d - R^T R_d w_d_dot)
// whose wrench [f; M] goes through a WrenchAllocator. Gains are given per unit mass and per
// unit inertia (K_x = m diag(k_x), K_R = J diag(k_R)), so one set serves any airframe;
// the defaults are tuned for the AscTec Firefly with the plant's motor lag at 200 Hz.
// w_d_dot is taken as zero (the attitude target carries no angular acceleration).
// RotorCommand::qp_iterations reports the allocation's active-set iterations (0 when the
// exact allocation fits the rotor bounds); objective and max_slack stay 0.
#include <memory>

#include "so3nmpc/control/cascade.hpp"
#include "so3nmpc/control/wrench_allocation.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc {

/// Defaults: natural frequency 3 rad/s, damping 0.9 per axis.
struct LeePositionGains {
  Vec3 k_position_1_s2 = Vec3(9.0, 9.0, 9.0);  ///< k_x / m
  Vec3 k_velocity_1_s = Vec3(5.4, 5.4, 5.4);   ///< k_v / m
  /// Largest angle of the thrust vector from vertical [rad].
  double max_tilt_rad = 1.0;
  /// The vertical thrust component is kept >= this fraction of m g.
  double min_vertical_thrust_fraction = 0.2;
  /// |T_d| is capped at this fraction of n f_max, leaving room for moments.
  double max_thrust_fraction = 0.9;
  /// Feed the rotor drag of the reference velocity forward (control/rotor_drag.hpp), as the
  /// LQR position loop does, so the two cascades compare on equal terms.
  bool rotor_drag_feedforward = true;
};

/// Defaults: roll/pitch 15 rad/s with damping 0.8 (faster loops ring against the rotor lag
/// and saturate, which starves the thrust), yaw 6 rad/s critically damped (little authority).
struct LeeAttitudeGains {
  Vec3 k_attitude_1_s2 = Vec3(225.0, 225.0, 36.0);  ///< K_R = J diag(k)
  Vec3 k_rate_1_s = Vec3(24.0, 24.0, 12.0);          ///< K_w = J diag(k)
  /// Lee's thrust f = T_d . (R e3): only the part along the current body axis is used.
  bool project_thrust = true;
  AllocationMethod allocation = AllocationMethod::kPrioritized;
};

struct GeometricSettings {
  LeePositionGains position;
  LeeAttitudeGains attitude;
};

/// Empty if `s` is usable; otherwise a message naming the bad field and its value.
std::string validate(const GeometricSettings& s);

/// Position/velocity PD with feed-forward acceleration: T_d = m (-k_x e_x - k_v e_v + a_d +
/// g e3), limited in tilt and magnitude; R_d = desiredAttitude(T_d, psi_d); omega_d by
/// flatness from T_d_dot = m j_d and the heading rate.
class LeePositionController final : public PositionController {
 public:
  LeePositionController(const Vehicle& vehicle, const LeePositionGains& gains);
  std::string name() const override { return "lee_position"; }
  AttitudeTarget update(const StateEstimate& x, const FlatReference& ref) override;
  /// Frees the heading: psi_d := the current heading from then on.
  void notifyRotorFailure(int rotor) override;
  void reset() override { free_heading_ = false; }

 private:
  double mass_, max_thrust_N_;
  double drag_per_mass_;
  LeePositionGains gains_;
  bool free_heading_ = false;
};

/// Lee's attitude law plus wrench allocation. On a rotor failure the failed rotor's bounds
/// become [0, 0] and, when the target frees the heading, the yaw components of e_R and e_w
/// are dropped.
class LeeAttitudeController final : public AttitudeController {
 public:
  LeeAttitudeController(const Vehicle& vehicle, const LeeAttitudeGains& gains);
  std::string name() const override { return "lee_attitude"; }
  RotorCommand update(const StateEstimate& x, const AttitudeTarget& target) override;
  void notifyRotorFailure(int rotor) override;
  void reset() override { allocator_.resetBounds(); }

  /// The moment M_B of the last update [N m] (before allocation).
  const Vec3& lastMoment() const { return moment_B_; }
  const WrenchAllocator& allocator() const { return allocator_; }

 private:
  Mat3 J_, K_R_, K_w_;
  double hover_thrust_N_;
  LeeAttitudeGains gains_;
  WrenchAllocator allocator_;
  Vec3 moment_B_ = Vec3::Zero();
};

/// The cascade, named "geometric". Throws std::invalid_argument if `settings` is invalid.
std::unique_ptr<CascadeController> makeGeometricController(const Vehicle& vehicle,
                                                           const GeometricSettings& settings = {});

}  // namespace so3nmpc
