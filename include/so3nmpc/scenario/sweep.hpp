#pragma once
// `attitude_sweep`: many independent recoveries from a 5 m hover. Each case hovers, then a plant
// event overwrites the attitude and body rate; the case succeeds if the vehicle comes back to a
// level hover. The cases are N attitudes uniform on SO(3) (Shoemake's uniform unit quaternions)
// with body rates uniform in the ellipsoid |omega_i / omega_max_i| <= rate_fraction, plus three
// exact half-turns about x, y and the diagonal (1, 1, 1)/sqrt(3), at zero rate: 180 deg from
// R_d = I, where the error function's gradient vanishes.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/scenario/runner.hpp"
#include "so3nmpc/scenario/scenario.hpp"

namespace so3nmpc {

/// The sweep's scenario name (the CLI contract).
inline constexpr const char* kAttitudeSweepName = "attitude_sweep";

struct AttitudeSweepSettings {
  int random_cases = 1000;
  bool include_half_turns = true;  ///< the three exact 180 deg cases, run first
  Vec3 hover_W = Vec3(0.0, 0.0, 5.0);
  /// Random rates lie in the ellipsoid |omega_i / omega_max_i| <= rate_fraction, omega_max the
  /// vehicle's rate limit (gyro range).
  double rate_fraction = 1.0;
  /// Hover before the attitude is overwritten [s]: the controller is in its steady state.
  double event_time_s = 0.5;
  /// Simulated time after the event [s]. Long enough to fly back: a recovery can leave the
  /// vehicle metres off, and the position loop returns at a bounded speed (1.6 m/s) and tilt
  /// (measured: from rest, every case of a 103-case sweep is back within 10 s, 75 % within 6 s).
  double recovery_window_s = 10.0;
  /// Success also needs, at the end, |p - hover_W| below this [m] ...
  double final_position_tolerance_m = 1.0;
  /// ... and |v| below this [m/s].
  double final_speed_tolerance_m_s = 0.5;
};

/// Empty if usable, else a message naming the field and value.
std::string validate(const AttitudeSweepSettings& s);

/// One initial condition of the sweep.
struct SweepCase {
  int index = 0;
  std::string kind;  ///< "half_turn_x", "half_turn_y", "half_turn_diagonal" or "random"
  Mat3 R_WB = Mat3::Identity();
  Vec3 omega_B = Vec3::Zero();
};

/// The cases for a vehicle whose rate limit is omega_max_rad_s; the same seed gives the same
/// cases. Half-turns first (if enabled), then random_cases random ones.
std::vector<SweepCase> attitudeSweepCases(const AttitudeSweepSettings& s,
                                          const Vec3& omega_max_rad_s, std::uint64_t seed);

/// The scenario of one case: hover at hover_W (heading 0), the case's attitude and rate set at
/// event_time_s, evaluated from then on. options.seed seeds the sensor noise of this case.
Scenario attitudeSweepScenario(const SweepCase& c, const AttitudeSweepSettings& s,
                               const ScenarioOptions& options = {});

/// The registry entry `attitude_sweep` as a single scenario: its first case (the half-turn
/// about x). Running the sweep itself is runAttitudeSweep (the CLI does that for this name).
Scenario makeAttitudeSweepScenario(const ScenarioOptions& options);

/// What one case did.
struct SweepCaseResult {
  SweepCase initial;
  Metrics metrics;
  bool success = false;
  std::string failure;  ///< why not, empty on success
  double final_position_error_m = 0.0;
  double final_speed_m_s = 0.0;
};

/// Flies one case (options used as given, seed included) and judges it: success = not crashed,
/// recovered (tilt < 10 deg and |omega| < 0.5 rad/s from some time on), and at the end within
/// final_position_tolerance_m of hover_W and slower than final_speed_tolerance_m_s. The full
/// run goes to *run if given.
SweepCaseResult runSweepCase(const SweepCase& c, const AttitudeSweepSettings& s,
                             const ScenarioOptions& options, const Vehicle& model,
                             Controller& controller, RunResult* run = nullptr);

/// The whole sweep.
struct SweepResult {
  std::string controller;
  std::string vehicle;
  AttitudeSweepSettings settings;
  std::uint64_t seed = 1;
  std::vector<SweepCaseResult> cases;
  int successes = 0;
  double success_rate = 0.0;
  /// Controller update times and QP iterations pooled over every step of every case.
  TimeStats solve_time_us;
  IterationStats qp_iterations;
  int total_steps = 0;
  double wall_time_s = 0.0;
  /// The full run of the worst case (first failure, else the longest recovery), for its log.
  std::optional<RunResult> worst_run;
};

/// Called after each case with (cases done, cases in total, failed cases so far).
using SweepProgress = std::function<void(int done, int total, int failed)>;

/// Flies every case with `controller` (reset before each). options: noise, delay and seed as
/// for a single run (case i's noise is seeded with seed + i); options.duration_s, if set,
/// replaces recovery_window_s. Throws std::invalid_argument for unusable settings.
SweepResult runAttitudeSweep(const AttitudeSweepSettings& s, const ScenarioOptions& options,
                             const Vehicle& model, Controller& controller,
                             const SweepProgress& progress = {});

/// The sweep's metrics as flat rows under the contract names, with sweep semantics:
/// success_rate, cases, successes; altitude_loss_m, recovery_time_s, max_position_error_m: the
/// worst case (recovery_time_s NaN if a case never recovered); altitude_loss_median_m and
/// recovery_time_median_s: the median over the cases (recovered ones for the latter); crashed:
/// 1 if any case crashed; solve_time_us and qp_iterations pooled over all
/// steps; relaxed_steps, failed_steps, command_violations: summed; thrust_saturated_fraction:
/// of all steps.
std::vector<std::pair<std::string, double>> sweepMetricsTable(const SweepResult& r);

}  // namespace so3nmpc
