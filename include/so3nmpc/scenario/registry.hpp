#pragma once
// The scenarios by name. Adding one: write its factory (Scenario f(const ScenarioOptions&))
// and add one line to the table in src/scenario/registry.cpp.
#include <functional>
#include <string>
#include <vector>

#include "so3nmpc/scenario/scenario.hpp"

namespace so3nmpc {

struct ScenarioEntry {
  std::string name;
  std::string description;
  std::function<Scenario(const ScenarioOptions&)> make;
};

/// Every registered scenario, in listing order.
const std::vector<ScenarioEntry>& scenarioRegistry();
std::vector<std::string> scenarioNames();
/// Throws std::invalid_argument naming `name` and listing the known names.
Scenario makeScenario(const std::string& name, const ScenarioOptions& options = {});

/// `hover`: start level at rest at (0, 0, 1) m, hold it for 10 s.
Scenario makeHoverScenario(const ScenarioOptions& options);
/// `step`: hover at (0, 0, 1) m; at t = 1 s the reference jumps 1 m along x; 6 s.
Scenario makeStepScenario(const ScenarioOptions& options);

}  // namespace so3nmpc
