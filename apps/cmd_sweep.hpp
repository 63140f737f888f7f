#pragma once
// The attitude sweep from the command line: `so3nmpc sweep` and `so3nmpc run attitude_sweep`
// both end up in runSweep.
#include <string>

#include "controller_config_options.hpp"
#include "so3nmpc/scenario/scenario.hpp"
#include "so3nmpc/scenario/sweep.hpp"

namespace so3nmpc::cli {

struct SweepArgs {
  std::string controller = "nmpc";
  std::string vehicle;  ///< empty: the Firefly
  std::string out;      ///< empty: out/attitude_sweep_CONTROLLER
  ScenarioOptions options;
  AttitudeSweepSettings settings;
  ControllerConfigPaths configs;
  int only_case = -1;  ///< >= 0: fly just this case (its index in sweep.csv) and log it in full
};

/// Flies the sweep with a progress bar on stderr; writes OUT/metrics.json, OUT/sweep.csv and
/// OUT/log.csv (the worst case) and prints a summary. Returns the exit code.
int runSweep(const SweepArgs& a);

}  // namespace so3nmpc::cli
