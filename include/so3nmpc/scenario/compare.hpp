#pragma once
// One scenario, several controllers, the metrics side by side: what `so3nmpc compare` prints
// and writes. The attitude sweep is compared on its summary (scenario/sweep.hpp).
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/runner.hpp"
#include "so3nmpc/scenario/scenario.hpp"
#include "so3nmpc/scenario/sweep.hpp"

namespace so3nmpc {

struct CompareSettings {
  /// Names from the controller factory, in column order.
  std::vector<std::string> controllers = {"nmpc", "geometric"};
  ScenarioOptions options;
  /// Used when the scenario is the attitude sweep.
  AttitudeSweepSettings sweep;
  /// Settings of every controller that has them.
  ControllerConfig config;
  /// Progress of the controller being run: (controller, fraction done in [0, 1]).
  std::function<void(const std::string& controller, double fraction)> progress;
};

/// One controller's column.
struct CompareColumn {
  std::string controller;
  std::optional<RunResult> run;      ///< a single scenario
  std::optional<SweepResult> sweep;  ///< the attitude sweep
  std::vector<std::pair<std::string, double>> metrics;  ///< metricsTable / sweepMetricsTable
};

struct CompareResult {
  std::string scenario;
  ScenarioOptions options;
  std::vector<CompareColumn> columns;
};

/// Runs `scenario` once per controller with `model` as the controllers' model. Every name is
/// checked before anything runs; throws std::invalid_argument naming an unknown scenario or
/// controller, an empty or duplicated controller list, or bad options.
CompareResult compareControllers(const std::string& scenario, const Vehicle& model,
                                 const CompareSettings& settings);

/// Metric names over all columns, in first-seen order.
std::vector<std::string> compareMetricNames(const CompareResult& r);

/// The value of `metric` in `column`; NaN if the column does not have it.
double compareValue(const CompareColumn& column, const std::string& metric);

/// The side-by-side table as aligned text: a header row of controller names, one row per
/// metric, "-" for a missing or non-finite value.
std::string formatCompareTable(const CompareResult& r);

}  // namespace so3nmpc
