#include "controller_config_options.hpp"

#include "so3nmpc/io/nmpc_config.hpp"
#include "so3nmpc/io/position_lqr_config.hpp"

namespace so3nmpc::cli {

void addControllerConfigOptions(CLI::App* app, ControllerConfigPaths* paths) {
  app->add_option("--nmpc-config", paths->nmpc,
                  "NMPC attitude loop settings (YAML; schema in configs/controllers/nmpc.yaml)")
      ->check(CLI::ExistingFile);
  app->add_option("--position-config", paths->position_lqr,
                  "LQR position loop settings (YAML; schema in "
                  "configs/controllers/position_lqr.yaml)")
      ->check(CLI::ExistingFile);
}

ControllerConfig loadControllerConfig(const ControllerConfigPaths& paths) {
  ControllerConfig c;
  if (!paths.nmpc.empty()) c.nmpc = loadNmpcConfig(paths.nmpc);
  if (!paths.position_lqr.empty()) c.position_lqr = loadPositionLqrConfig(paths.position_lqr);
  return c;
}

}  // namespace so3nmpc::cli
