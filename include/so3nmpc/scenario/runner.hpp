#pragma once
// The closed loop: the plant steps at its own rate, the controller runs at the scenario's
// rate and its command is held in between (zero-order hold). Each update is timed with
// std::chrono::steady_clock and checked (finite, right size, inside the bounds).
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/scenario/metrics.hpp"
#include "so3nmpc/scenario/scenario.hpp"

namespace so3nmpc {

struct RunOptions {
  /// Called with (t, duration) about every progress_period_s of simulated time.
  std::function<void(double t_s, double duration_s)> progress;
  double progress_period_s = 0.1;
  /// End the run at the first crash (z < 0 or non-finite state).
  bool stop_on_crash = true;
};

struct RunResult {
  std::string scenario;
  std::string controller;
  std::string vehicle;
  double f_min_N = 0.0;
  double f_max_N = 0.0;
  RunLog log;
  Metrics metrics;
  double wall_time_s = 0.0;
  std::int64_t plant_steps = 0;
  bool stopped_early = false;  ///< ended by a crash before the scenario's duration
  /// With Scenario::failure_detection: the rotor the detector declared (-1: none) and the
  /// time of the sample that declared it (NaN: none).
  int detected_rotor = -1;
  double detection_time_s = std::numeric_limits<double>::quiet_NaN();
};

/// True if `cmd` has one finite thrust per rotor of `vehicle`, each within [f_min, f_max]
/// (1e-9 N of slack for rounding).
bool commandValid(const RotorCommand& cmd, const Vehicle& vehicle);

/// Flies `scenario` with `controller`, whose model is `model` (also the truth vehicle unless
/// the scenario brings its own). The controller and the reference are reset first. Throws
/// std::invalid_argument if the scenario is invalid or its rates do not divide.
RunResult runScenario(const Scenario& scenario, const Vehicle& model, Controller& controller,
                      const RunOptions& options = {});

}  // namespace so3nmpc
