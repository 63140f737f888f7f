#pragma once
// The controllers by name. Adding one: one line in the table in
// src/scenario/controller_factory.cpp.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "so3nmpc/control/controller.hpp"
#include "so3nmpc/model/vehicle.hpp"

namespace so3nmpc {

struct ControllerEntry {
  std::string name;
  std::string description;
  std::function<std::unique_ptr<Controller>(const Vehicle&)> make;
};

/// Every registered controller, in listing order.
const std::vector<ControllerEntry>& controllerRegistry();
std::vector<std::string> controllerNames();
/// Throws std::invalid_argument naming `name` and listing the known names.
std::unique_ptr<Controller> makeController(const std::string& name, const Vehicle& vehicle);

}  // namespace so3nmpc
