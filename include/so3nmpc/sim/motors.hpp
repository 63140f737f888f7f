#pragma once
// The rotors of the truth model: first-order lag on thrust, saturation, efficiency loss.
//
// The lag acts on THRUST (not rotor speed): f_dot = (f_cmd - f) / tau, with tau = tau_up
// when f_cmd > f and tau_down otherwise, f_cmd clamped to [f_min, f_max]. It is integrated
// exactly over a step with the command held, f(t + s) = f_cmd + (f - f_cmd) exp(-s / tau), so
// the response reaches 63.2 % of a step at t = tau whatever the step size, and f never leaves
// [f_min, f_max]. A rotor's delivered thrust is efficiency * f.
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc {

class MotorBank {
 public:
  /// `dt_s` is the plant step; the decay factors for a full and a half step are computed here.
  MotorBank(const Vehicle& vehicle, double dt_s, bool dynamics);

  /// Motor states := `thrust_N` (clamped), efficiencies := 1, command := the same thrusts.
  void reset(const RotorVec& thrust_N);
  /// Held until the next call; clamped to [f_min, f_max]. Non-finite entries keep the
  /// previous command for that rotor.
  void setCommand(const RotorVec& thrust_cmd_N);
  void setEfficiency(int rotor, double efficiency) { efficiency_(rotor) = efficiency; }

  /// Delivered thrusts now, after half a step and after a full step (command held); used by
  /// the integrator's stages. Does not change the state.
  void preview(RotorVec* now, RotorVec* half, RotorVec* full) const;
  /// Advances the motor states by one step.
  void step();

  const RotorVec& command() const { return command_; }
  const RotorVec& state() const { return f_; }
  const RotorVec& efficiency() const { return efficiency_; }
  /// efficiency * state.
  RotorVec delivered() const { return efficiency_.cwiseProduct(f_); }

 private:
  double decay(int i, bool half) const;

  int n_;
  double f_min_, f_max_;
  bool dynamics_;
  double a_up_, a_down_, a_up_half_, a_down_half_;
  RotorVec f_, command_, efficiency_;
};

}  // namespace so3nmpc
