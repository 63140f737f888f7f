#pragma once
// The attitude sweep's files: metrics.json (the summary under the contract names, with
// success_rate, the settings and the failed cases) and sweep.csv (one row per case).
#include <string>

#include "so3nmpc/scenario/scenario.hpp"
#include "so3nmpc/scenario/sweep.hpp"

namespace so3nmpc {

/// The JSON text (pretty-printed): identity (scenario, controller, vehicle, seed, noise,
/// delay_ms), the settings, every row of sweepMetricsTable (solve_time_us and qp_iterations as
/// nested objects, null for NaN) and "failures": [{index, kind, reason}].
std::string sweepMetricsToJson(const SweepResult& r, const ScenarioOptions& options);
/// Writes sweepMetricsToJson to `path`; throws std::runtime_error naming `path` on failure.
void writeSweepMetricsJson(const SweepResult& r, const ScenarioOptions& options,
                           const std::string& path);

/// Header: index, kind, the initial attitude as quaternion q_{w,x,y,z} and its tilt_deg, the
/// initial omega_{x,y,z}_rad_s, success, altitude_loss_m, recovery_time_s (empty if never),
/// max_position_error_m, final_position_error_m, final_speed_m_s, crashed, solve_time_us_max,
/// failure (quoted).
std::string sweepCsv(const SweepResult& r);
/// Writes sweepCsv to `path`; throws std::runtime_error naming `path` on failure.
void writeSweepCsv(const SweepResult& r, const std::string& path);

}  // namespace so3nmpc
