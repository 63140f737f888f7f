#pragma once
// compare.json and compare.csv: the metrics of one scenario under several controllers.
#include <string>

#include "so3nmpc/scenario/compare.hpp"

namespace so3nmpc {

/// {"scenario", "seed", "noise", "delay_ms", "controllers": [names in column order],
///  "metrics": {controller: the run's metrics.json object (or the sweep's)}}.
std::string compareToJson(const CompareResult& r);
/// Writes compareToJson to `path`; throws std::runtime_error naming `path` on failure.
void writeCompareJson(const CompareResult& r, const std::string& path);

/// Header `metric,<controller>...`; one row per metric (compareMetricNames), values with 10
/// significant digits, empty for NaN or missing.
std::string compareCsv(const CompareResult& r);
/// Writes compareCsv to `path`; throws std::runtime_error naming `path` on failure.
void writeCompareCsv(const CompareResult& r, const std::string& path);

}  // namespace so3nmpc
