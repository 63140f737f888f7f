#pragma once
// metrics.json: the run's identity (scenario, controller, vehicle, options) and every metric
// under the names of scenario/metrics.hpp; nested objects for solve_time_us and qp_iterations;
// null for a metric that has no value (NaN, e.g. never recovered).
#include <string>

#include "so3nmpc/scenario/runner.hpp"
#include "so3nmpc/scenario/scenario.hpp"

namespace so3nmpc {

/// The JSON text (pretty-printed, two-space indent).
std::string metricsToJson(const RunResult& result, const ScenarioOptions& options);
/// Writes metricsToJson to `path`; throws std::runtime_error naming `path` on failure.
void writeMetricsJson(const RunResult& result, const ScenarioOptions& options,
                      const std::string& path);

}  // namespace so3nmpc
