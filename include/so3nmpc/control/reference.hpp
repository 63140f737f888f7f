#pragma once
// Where the flat reference comes from: a source sampled at the controller rate. Sources may
// be stateful (a waypoint follower switches corners when the vehicle is close), so they see
// the state estimate and can be reset.
#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/core/types.hpp"

namespace so3nmpc {

class ReferenceSource {
 public:
  virtual ~ReferenceSource() = default;
  /// The reference at time t_s given the current estimate. Must not allocate.
  virtual FlatReference sample(double t_s, const StateEstimate& x) = 0;
  /// Back to the state before the first sample.
  virtual void reset() {}
};

/// The same reference forever.
class ConstantReference final : public ReferenceSource {
 public:
  explicit ConstantReference(const FlatReference& ref) : ref_(ref) {}
  FlatReference sample(double /*t_s*/, const StateEstimate& /*x*/) override { return ref_; }

 private:
  FlatReference ref_;
};

/// `before` until t_step_s, `after` from then on (a discontinuous set-point change: the
/// derivatives are whatever the two samples carry, normally zero).
class StepReference final : public ReferenceSource {
 public:
  StepReference(const FlatReference& before, const FlatReference& after, double t_step_s)
      : before_(before), after_(after), t_step_s_(t_step_s) {}
  FlatReference sample(double t_s, const StateEstimate& /*x*/) override {
    return t_s < t_step_s_ ? before_ : after_;
  }
  double stepTime() const { return t_step_s_; }

 private:
  FlatReference before_, after_;
  double t_step_s_;
};

/// A hover set-point: position, heading, all derivatives zero.
inline FlatReference hoverReference(const Vec3& p_W, double yaw_rad = 0.0) {
  FlatReference r;
  r.p_W = p_W;
  r.yaw_rad = yaw_rad;
  return r;
}

/// Body rate omega_D (in the desired frame) of R_d(t) = so3::desiredAttitude(T_d(t), psi(t))
/// when the thrust vector moves at T_d_dot and the heading at psi_dot: differential flatness,
/// omega_D = (R_d^T R_d_dot)^vee with the derivative of each normalisation taken analytically.
/// Both of desiredAttitude's branches are differentiated exactly (flatAttitude in
/// control/flatness.hpp, which this forwards to); below min_thrust R_d is
/// level at the heading, so the rate is psi_dot e3. Non-finite input gives zero.
Vec3 desiredBodyRate(const Vec3& T_d, const Vec3& T_d_dot, double psi_d, double psi_dot,
                     double min_thrust = 1e-6);

}  // namespace so3nmpc
