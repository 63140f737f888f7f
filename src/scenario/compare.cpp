// Runs one scenario with several controllers and lays the metrics side by side.
#include "so3nmpc/scenario/compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/registry.hpp"

namespace so3nmpc {

namespace {

void checkNames(const std::string& scenario, const std::vector<std::string>& controllers) {
  if (scenario != kAttitudeSweepName) makeScenario(scenario);  // throws naming the known ones
  if (controllers.empty()) throw std::invalid_argument("compare: the controller list is empty");
  const std::vector<std::string> known = controllerNames();
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    const std::string& c = controllers[i];
    if (std::find(known.begin(), known.end(), c) == known.end()) {
      std::string list;
      for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
      throw std::invalid_argument("unknown controller '" + c + "' (known: " + list + ")");
    }
    if (std::find(controllers.begin(), controllers.begin() + static_cast<long>(i), c) !=
        controllers.begin() + static_cast<long>(i)) {
      throw std::invalid_argument("compare: controller '" + c + "' is listed twice");
    }
  }
}

}  // namespace

CompareResult compareControllers(const std::string& scenario, const Vehicle& model,
                                 const CompareSettings& settings) {
  checkNames(scenario, settings.controllers);
  CompareResult out;
  out.scenario = scenario;
  out.options = settings.options;
  for (const std::string& name : settings.controllers) {
    const std::unique_ptr<Controller> controller = makeController(name, model, settings.config);
    CompareColumn col;
    col.controller = name;
    if (scenario == kAttitudeSweepName) {
      SweepProgress progress;
      if (settings.progress) {
        progress = [&](int done, int total, int /*failed*/) {
          settings.progress(name, static_cast<double>(done) / std::max(total, 1));
        };
      }
      col.sweep = runAttitudeSweep(settings.sweep, settings.options, model, *controller, progress);
      col.metrics = sweepMetricsTable(*col.sweep);
    } else {
      const Scenario s = makeScenario(scenario, settings.options);
      RunOptions run_options;
      if (settings.progress) {
        run_options.progress = [&](double t, double duration) {
          settings.progress(name, duration > 0.0 ? t / duration : 1.0);
        };
      }
      col.run = runScenario(s, model, *controller, run_options);
      col.metrics = metricsTable(col.run->metrics);
      if (col.run->detected_rotor >= 0) {
        col.metrics.emplace_back("detected_rotor", col.run->detected_rotor);
        col.metrics.emplace_back("detection_time_s", col.run->detection_time_s);
      }
    }
    if (settings.progress) settings.progress(name, 1.0);
    out.columns.push_back(std::move(col));
  }
  return out;
}

std::vector<std::string> compareMetricNames(const CompareResult& r) {
  std::vector<std::string> names;
  for (const CompareColumn& c : r.columns) {
    for (const auto& [name, value] : c.metrics) {
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
    }
  }
  return names;
}

double compareValue(const CompareColumn& column, const std::string& metric) {
  for (const auto& [name, value] : column.metrics) {
    if (name == metric) return value;
  }
  return Metrics::kNaN;
}

std::string formatCompareTable(const CompareResult& r) {
  const std::vector<std::string> names = compareMetricNames(r);
  std::size_t name_width = std::string("metric").size();
  for (const std::string& n : names) name_width = std::max(name_width, n.size());
  std::vector<std::size_t> widths;
  std::vector<std::vector<std::string>> cells(names.size());
  for (const CompareColumn& c : r.columns) {
    std::size_t w = std::max<std::size_t>(c.controller.size(), 10);
    for (std::size_t i = 0; i < names.size(); ++i) {
      const double v = compareValue(c, names[i]);
      char buf[32] = "-";
      // Integral values (counts, flags) print without decimals, large ones with one, the rest
      // with 4 significant digits.
      if (std::isfinite(v)) {
        if (v == std::round(v) && std::abs(v) < 1e9)
          std::snprintf(buf, sizeof buf, "%.0f", v);
        else if (std::abs(v) >= 100.0)
          std::snprintf(buf, sizeof buf, "%.1f", v);
        else
          std::snprintf(buf, sizeof buf, "%.4g", v);
      }
      cells[i].emplace_back(buf);
      w = std::max(w, cells[i].back().size());
    }
    widths.push_back(w);
  }
  std::string out;
  auto pad = [](const std::string& s, std::size_t w, bool right) {
    const std::string fill(w > s.size() ? w - s.size() : 0, ' ');
    return right ? fill + s : s + fill;
  };
  out += pad("metric", name_width, false);
  for (std::size_t k = 0; k < r.columns.size(); ++k)
    out += "  " + pad(r.columns[k].controller, widths[k], true);
  out += "\n";
  for (std::size_t i = 0; i < names.size(); ++i) {
    out += pad(names[i], name_width, false);
    for (std::size_t k = 0; k < r.columns.size(); ++k)
      out += "  " + pad(cells[i][k], widths[k], true);
    out += "\n";
  }
  return out;
}

}  // namespace so3nmpc
