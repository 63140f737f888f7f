#pragma once
// The controllers by name. Adding one: one line in the table in
// src/scenario/controller_factory.cpp.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/control/position_lqr.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/nmpc/nmpc_attitude_controller.hpp"

namespace so3nmpc {

/// Settings for the controllers that have them; an empty field means that part's defaults
/// (configs/controllers/*.yaml equal the defaults). A controller ignores parts it has not got.
struct ControllerConfig {
  std::optional<PositionLqrSettings> position_lqr;
  std::optional<nmpc::NmpcControllerSettings> nmpc;
};

struct ControllerEntry {
  std::string name;
  std::string description;
  std::function<std::unique_ptr<Controller>(const Vehicle&, const ControllerConfig&)> make;
};

/// Every registered controller, in listing order.
const std::vector<ControllerEntry>& controllerRegistry();
std::vector<std::string> controllerNames();
/// Throws std::invalid_argument naming `name` and listing the known names.
std::unique_ptr<Controller> makeController(const std::string& name, const Vehicle& vehicle,
                                           const ControllerConfig& config = {});

}  // namespace so3nmpc
