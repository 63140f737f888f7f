#include "so3nmpc/scenario/controller_factory.hpp"

#include <stdexcept>

#include "so3nmpc/control/cascade.hpp"
#include "so3nmpc/control/geometric_controller.hpp"
#include "so3nmpc/control/position_lqr.hpp"
#include "so3nmpc/nmpc/nmpc_attitude_controller.hpp"

namespace so3nmpc {

const std::vector<ControllerEntry>& controllerRegistry() {
  static const std::vector<ControllerEntry> table = {
      {"geometric",
       "Lee-Leok-McClamroch SE(3) tracking controller with prioritised wrench allocation",
       [](const Vehicle& v, const ControllerConfig&) -> std::unique_ptr<Controller> {
         return makeGeometricController(v);
       }},
      {"nmpc",
       "LQR position loop over the paper's RTI NMPC attitude loop on SO(3) (reference governor "
       "for large errors)",
       [](const Vehicle& v, const ControllerConfig& c) -> std::unique_ptr<Controller> {
         return std::make_unique<CascadeController>(
             std::make_unique<PositionLqrController>(v, c.position_lqr.value_or(PositionLqrSettings{})),
             nmpc::makeNmpcAttitudeController(v, c.nmpc.value_or(nmpc::NmpcControllerSettings{})),
             "nmpc");
       }},
  };
  return table;
}

std::vector<std::string> controllerNames() {
  std::vector<std::string> names;
  for (const ControllerEntry& e : controllerRegistry()) names.push_back(e.name);
  return names;
}

std::unique_ptr<Controller> makeController(const std::string& name, const Vehicle& vehicle,
                                           const ControllerConfig& config) {
  for (const ControllerEntry& e : controllerRegistry()) {
    if (e.name == name) return e.make(vehicle, config);
  }
  std::string known;
  for (const ControllerEntry& e : controllerRegistry())
    known += (known.empty() ? "" : ", ") + e.name;
  throw std::invalid_argument("unknown controller '" + name + "' (known: " + known + ")");
}

}  // namespace so3nmpc
