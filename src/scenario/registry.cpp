#include "so3nmpc/scenario/registry.hpp"

#include <stdexcept>

#include "so3nmpc/scenario/paper_scenarios.hpp"
#include "so3nmpc/scenario/sweep.hpp"

namespace so3nmpc {

namespace {

using Factory = Scenario (*)(const ScenarioOptions&);

std::vector<ScenarioEntry> buildTable() {
  // One line per scenario; the description comes from the scenario itself.
  const std::pair<const char*, Factory> factories[] = {
      {"hover", makeHoverScenario},
      {"step", makeStepScenario},
      {"flip_recovery", makeFlipRecoveryScenario},
      {"spiral", makeSpiralScenario},
      {"square", makeSquareScenario},
      {"square_rotor_failure", makeSquareRotorFailureScenario},
      {kAttitudeSweepName, makeAttitudeSweepScenario},
  };
  std::vector<ScenarioEntry> table;
  for (const auto& [name, make] : factories) table.push_back({name, make({}).description, make});
  return table;
}

}  // namespace

const std::vector<ScenarioEntry>& scenarioRegistry() {
  static const std::vector<ScenarioEntry> table = buildTable();
  return table;
}

std::vector<std::string> scenarioNames() {
  std::vector<std::string> names;
  for (const ScenarioEntry& e : scenarioRegistry()) names.push_back(e.name);
  return names;
}

Scenario makeScenario(const std::string& name, const ScenarioOptions& options) {
  for (const ScenarioEntry& e : scenarioRegistry()) {
    if (e.name == name) return e.make(options);
  }
  std::string known;
  for (const ScenarioEntry& e : scenarioRegistry()) known += (known.empty() ? "" : ", ") + e.name;
  throw std::invalid_argument("unknown scenario '" + name + "' (known: " + known + ")");
}

}  // namespace so3nmpc
