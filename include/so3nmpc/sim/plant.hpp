#pragma once
// The simulated vehicle: its own truth Vehicle, motors, rigid body, sensor and event timeline,
// advanced in fixed steps. Everything is sized at construction; step() and measure() do not
// allocate.
#include <cstdint>
#include <vector>

#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/sim/events.hpp"
#include "so3nmpc/sim/motors.hpp"
#include "so3nmpc/sim/plant_settings.hpp"
#include "so3nmpc/sim/plant_state.hpp"
#include "so3nmpc/sim/rigid_body.hpp"
#include "so3nmpc/sim/sensor.hpp"

namespace so3nmpc {

class Plant {
 public:
  /// Throws std::invalid_argument naming the bad field of `truth`, `settings` or `events`.
  Plant(const VehicleParams& truth, const PlantSettings& settings,
        std::vector<PlantEvent> events = {});

  /// Time := 0, state := `initial` (empty rotor thrusts = hover), rotor efficiencies := 1,
  /// events rearmed, sensor refilled and reseeded with settings().seed. Throws
  /// std::invalid_argument if `initial` is not finite, R_WB is not a rotation, or the rotor
  /// count is wrong.
  void reset(const PlantState& initial);

  /// Rotor thrusts to hold from now on (zero-order hold); clamped to [f_min, f_max]; a
  /// non-finite entry keeps that rotor's previous command. Throws on a wrong size.
  void setCommand(const RotorVec& thrust_cmd_N);

  /// Fires the events due at the current time, then advances one step.
  void step();

  /// The controller's view of the state (delayed and noisy as configured).
  StateEstimate measure() { return sensor_.measure(); }

  const PlantState& state() const { return state_; }
  double time() const { return static_cast<double>(steps_) * settings_.dt_s; }
  std::int64_t stepCount() const { return steps_; }
  const Vehicle& vehicle() const { return model_.vehicle(); }
  const PlantSettings& settings() const { return settings_; }
  const std::vector<PlantEvent>& events() const { return events_; }
  /// The command being held (after clamping).
  const RotorVec& command() const { return motors_.command(); }
  const RotorVec& rotorEfficiency() const { return motors_.efficiency(); }

 private:
  void fireEvents();
  ExternalWrench externalWrench(double t_mid) const;

  PlantSettings settings_;
  RigidBodyModel model_;
  MotorBank motors_;
  Sensor sensor_;
  std::vector<PlantEvent> events_;  // sorted by time
  std::size_t next_event_ = 0;
  std::int64_t steps_ = 0;
  RigidBodyState body_;
  PlantState state_;
  RotorVec f0_, f_half_, f1_;
};

}  // namespace so3nmpc
