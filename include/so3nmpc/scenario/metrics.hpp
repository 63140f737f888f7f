#pragma once
// The logged run and the numbers computed from it. The metric names are the contract with
// metrics.json and the compare table (issue 4): altitude_loss_m, recovery_time_s,
// rms_position_error_m, max_position_error_m, rms_heading_error_rad, crashed, solve_time_us
// {median, p99, max}, qp_iterations {median, max}, relaxed_steps, thrust_saturated_fraction.
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "so3nmpc/core/status.hpp"
#include "so3nmpc/core/types.hpp"
#include "so3nmpc/scenario/scenario.hpp"

namespace so3nmpc {

/// One controller step: the truth state when the command was computed, what was asked, what
/// was sent, what the rotors delivered, and what the controller reported.
struct LogRow {
  double t_s = 0.0;
  Vec3 p_W = Vec3::Zero();
  Vec3 v_W = Vec3::Zero();
  Vec4 q_WB = Vec4(1.0, 0.0, 0.0, 0.0);  ///< unit quaternion (w, x, y, z), w >= 0
  Mat3 R_WB = Mat3::Identity();
  Vec3 omega_B = Vec3::Zero();
  Vec3 p_ref_W = Vec3::Zero();
  Vec3 v_ref_W = Vec3::Zero();
  double yaw_ref_rad = 0.0;
  Mat3 R_d = Mat3::Identity();
  Vec3 omega_d = Vec3::Zero();
  double thrust_d_N = 0.0;
  RotorVec thrust_cmd_N;  ///< as sent by the controller (before the plant clamps it)
  RotorVec thrust_N;      ///< delivered by the rotors at t_s
  ControlStatus status = ControlStatus::kOk;
  bool command_valid = true;  ///< finite, right size and inside [f_min, f_max]
  double compute_time_us = 0.0;
  int qp_iterations = 0;
  double objective = 0.0;
  double max_slack = 0.0;
  bool governed = false;
  bool spin_target = false;
  bool recovery_law = false;  ///< the NMPC flew its recovery law (nmpc/recovery_law.hpp)
};

struct RunLog {
  int rotor_count = 0;
  std::vector<LogRow> rows;  ///< reserved for the whole run before it starts
};

struct TimeStats {
  double median = 0.0;
  double p99 = 0.0;
  double max = 0.0;
};

struct IterationStats {
  double median = 0.0;
  int max = 0;
};

struct Metrics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  /// max(0, z(evaluation start) - min z after it).
  double altitude_loss_m = 0.0;
  /// From the evaluation start until tilt < recovery_tilt and |omega| < recovery_rate hold for
  /// the rest of the run; NaN if they never do.
  double recovery_time_s = kNaN;
  double rms_position_error_m = 0.0;  ///< over the whole run
  double max_position_error_m = 0.0;
  double rms_heading_error_rad = 0.0;  ///< wrapped heading(R) - yaw_ref
  bool crashed = false;                ///< z < 0 or a non-finite state at any step
  TimeStats solve_time_us;             ///< controller update wall time
  IterationStats qp_iterations;
  int relaxed_steps = 0;                   ///< status kRelaxed
  int failed_steps = 0;                    ///< iteration limit, fallback or invalid input
  double thrust_saturated_fraction = 0.0;  ///< steps with a commanded rotor on a bound
  int command_violations = 0;              ///< commands that were not finite or in bounds
  /// Step scenarios only: time from the step until |p - target| stays in the band (NaN if
  /// never) and the largest travel past the target along the step, as a fraction of it.
  std::optional<double> settling_time_s;
  std::optional<double> overshoot_fraction;
  int steps = 0;
  double duration_s = 0.0;  ///< simulated time covered by the log
};

/// Computes every metric from `log`; [f_min_N, f_max_N] are the bounds saturation refers to.
Metrics computeMetrics(const RunLog& log, const MetricsSpec& spec, double f_min_N, double f_max_N);

/// Flat (name, value) rows, nested names dotted ("solve_time_us.median"), booleans as 0/1,
/// absent optional metrics left out: for side-by-side tables.
std::vector<std::pair<std::string, double>> metricsTable(const Metrics& m);

/// The q-quantile (0..1) of `values` by linear interpolation; 0 for an empty set.
double quantile(std::vector<double> values, double q);

}  // namespace so3nmpc
