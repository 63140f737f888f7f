#pragma once
// One experiment: the initial state, the reference, the events, the plant settings and the
// controller rate. Plain data; the runner flies it.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "so3nmpc/control/failure_detector.hpp"
#include "so3nmpc/control/reference.hpp"
#include "so3nmpc/model/vehicle_params.hpp"
#include "so3nmpc/sim/events.hpp"
#include "so3nmpc/sim/plant_settings.hpp"
#include "so3nmpc/sim/plant_state.hpp"

namespace so3nmpc {

/// A set-point step, for the overshoot and settling metrics.
struct StepSpec {
  double t_s = 0.0;
  Vec3 from_W = Vec3::Zero();
  Vec3 to_W = Vec3::Zero();
  /// Settled once |p - to| stays within this fraction of |to - from|.
  double settling_band_fraction = 0.02;
};

/// What the metrics need to know about the scenario.
struct MetricsSpec {
  /// Altitude loss and recovery time are measured from here (an event's time, or 0).
  double evaluation_start_s = 0.0;
  /// Recovered: tilt below this and |omega| below recovery_rate_rad_s from then on.
  double recovery_tilt_rad = 10.0 * M_PI / 180.0;
  double recovery_rate_rad_s = 0.5;
  std::optional<StepSpec> step;
};

/// Options every scenario factory understands (the CLI's run flags).
struct ScenarioOptions {
  std::optional<double> duration_s;  ///< overrides the scenario's own duration
  std::uint64_t seed = 1;
  bool noise = false;                ///< NoiseSettings::typical() on the state estimate
  double delay_s = 0.0;              ///< measurement delay
};

struct Scenario {
  std::string name;
  std::string description;
  double duration_s = 0.0;
  PlantState initial_state;
  /// Builds a fresh reference source for each run (sources may be stateful).
  std::function<std::unique_ptr<ReferenceSource>()> make_reference;
  std::vector<PlantEvent> events;
  PlantSettings plant;
  double controller_rate_hz = 200.0;
  /// Truth vehicle if it differs from the controller's model (otherwise the model's).
  std::optional<VehicleParams> plant_vehicle;
  MetricsSpec metrics;
  /// If set, the runner feeds a RotorFailureDetector (built for the controller's model) with
  /// every estimate and held command, and calls Controller::notifyRotorFailure once it
  /// declares a rotor. Empty: the controller is never told.
  std::optional<FailureDetectorSettings> failure_detection;
};

/// Applies the common options (duration, seed, noise, delay) to a scenario; throws
/// std::invalid_argument naming the option if a value is out of range.
void applyOptions(const ScenarioOptions& options, Scenario* scenario);

/// Empty if `s` can be run; otherwise a message naming the bad field.
std::string validate(const Scenario& s);

}  // namespace so3nmpc
