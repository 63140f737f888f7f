#include "so3nmpc/scenario/controller_factory.hpp"

#include <stdexcept>

#include "so3nmpc/control/geometric_controller.hpp"

namespace so3nmpc {

const std::vector<ControllerEntry>& controllerRegistry() {
  static const std::vector<ControllerEntry> table = {
      {"geometric",
       "Lee-Leok-McClamroch SE(3) tracking controller with prioritised wrench allocation",
       [](const Vehicle& v) -> std::unique_ptr<Controller> { return makeGeometricController(v); }},
  };
  return table;
}

std::vector<std::string> controllerNames() {
  std::vector<std::string> names;
  for (const ControllerEntry& e : controllerRegistry()) names.push_back(e.name);
  return names;
}

std::unique_ptr<Controller> makeController(const std::string& name, const Vehicle& vehicle) {
  for (const ControllerEntry& e : controllerRegistry()) {
    if (e.name == name) return e.make(vehicle);
  }
  std::string known;
  for (const ControllerEntry& e : controllerRegistry())
    known += (known.empty() ? "" : ", ") + e.name;
  throw std::invalid_argument("unknown controller '" + name + "' (known: " + known + ")");
}

}  // namespace so3nmpc
