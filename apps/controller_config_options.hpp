#pragma once
// --nmpc-config and --position-config, shared by run, compare, sweep (and bench).
#include <CLI/CLI.hpp>
#include <string>

#include "so3nmpc/scenario/controller_factory.hpp"

namespace so3nmpc::cli {

struct ControllerConfigPaths {
  std::string nmpc;          ///< empty: NmpcControllerSettings{} (= configs/controllers/nmpc.yaml)
  std::string position_lqr;  ///< empty: PositionLqrSettings{} (= configs/controllers/position_lqr.yaml)
};

/// Adds the two options to `app`; the files must exist (checked by CLI11 before anything runs).
void addControllerConfigOptions(CLI::App* app, ControllerConfigPaths* paths);

/// Loads the files that were given; ConfigError naming the file, field and value if one is bad.
ControllerConfig loadControllerConfig(const ControllerConfigPaths& paths);

}  // namespace so3nmpc::cli
