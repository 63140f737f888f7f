#include "so3nmpc/io/compare_writer.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "so3nmpc/io/metrics_writer.hpp"
#include "so3nmpc/io/sweep_writer.hpp"
#include "text_file.hpp"

namespace so3nmpc {

std::string compareToJson(const CompareResult& r) {
  nlohmann::ordered_json j;
  j["scenario"] = r.scenario;
  j["seed"] = r.options.seed;
  j["noise"] = r.options.noise;
  j["delay_ms"] = r.options.delay_s * 1e3;
  nlohmann::ordered_json names = nlohmann::ordered_json::array();
  nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
  for (const CompareColumn& c : r.columns) {
    names.push_back(c.controller);
    // Each column is exactly what `so3nmpc run` writes as metrics.json for it.
    const std::string text =
        c.sweep ? sweepMetricsToJson(*c.sweep, r.options)
                : (c.run ? metricsToJson(*c.run, r.options) : std::string("null"));
    metrics[c.controller] = nlohmann::ordered_json::parse(text);
  }
  j["controllers"] = names;
  j["metrics"] = metrics;
  return j.dump(2) + "\n";
}

void writeCompareJson(const CompareResult& r, const std::string& path) {
  detail::writeTextFile(path, compareToJson(r), "compare metrics");
}

std::string compareCsv(const CompareResult& r) {
  std::string out = "metric";
  for (const CompareColumn& c : r.columns) out += "," + c.controller;
  out += "\n";
  for (const std::string& name : compareMetricNames(r)) {
    out += name;
    for (const CompareColumn& c : r.columns) {
      const double v = compareValue(c, name);
      out += ",";
      if (std::isfinite(v)) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.10g", v);
        out += buf;
      }
    }
    out += "\n";
  }
  return out;
}

void writeCompareCsv(const CompareResult& r, const std::string& path) {
  detail::writeTextFile(path, compareCsv(r), "compare table");
}

}  // namespace so3nmpc
