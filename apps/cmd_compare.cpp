// so3nmpc compare SCENARIO: the scenario under each controller, metrics side by side; writes
// DIR/compare.json, DIR/compare.csv and each controller's own files in DIR/CONTROLLER/.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "controller_config_options.hpp"
#include "commands.hpp"
#include "progress_bar.hpp"
#include "so3nmpc/io/compare_writer.hpp"
#include "so3nmpc/io/log_writer.hpp"
#include "so3nmpc/io/metrics_writer.hpp"
#include "so3nmpc/io/sweep_writer.hpp"
#include "so3nmpc/scenario/compare.hpp"

namespace so3nmpc::cli {

namespace {

struct CompareArgs {
  std::string scenario;
  std::vector<std::string> controllers = {"nmpc", "geometric"};
  std::string vehicle;
  std::string out;
  std::uint64_t seed = 1;
  std::optional<double> duration_s;
  bool noise = false;
  double delay_ms = 0.0;
  int sweep_count = AttitudeSweepSettings{}.random_cases;
  ControllerConfigPaths configs;
};

bool makeDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    std::fprintf(stderr, "so3nmpc: error: cannot create output directory '%s': %s\n", dir.c_str(),
                 ec.message().c_str());
  }
  return !ec;
}

int compareCommand(const CompareArgs& a) {
  CompareSettings s;
  s.config = loadControllerConfig(a.configs);
  s.controllers = a.controllers;
  s.options.duration_s = a.duration_s;
  s.options.seed = a.seed;
  s.options.noise = a.noise;
  s.options.delay_s = a.delay_ms * 1e-3;
  s.sweep.random_cases = a.sweep_count;
  const Vehicle vehicle(loadVehicleOrDefault(a.vehicle));
  const std::string out = a.out.empty() ? "out/compare_" + a.scenario : a.out;
  if (!makeDir(out)) return kExitFailure;

  std::unique_ptr<ProgressBar> bar;
  std::string current;
  s.progress = [&](const std::string& controller, double fraction) {
    if (controller != current) {
      bar.reset();  // ends the previous controller's line
      // Single runs take seconds: a bar on a terminal only. The sweep takes minutes: always.
      bar = std::make_unique<ProgressBar>(a.scenario + "/" + controller,
                                          a.scenario == kAttitudeSweepName);
      current = controller;
    }
    bar->update(fraction);
  };
  const CompareResult r = compareControllers(a.scenario, vehicle, s);
  bar.reset();

  for (const CompareColumn& c : r.columns) {
    const std::string dir = out + "/" + c.controller;
    if (!makeDir(dir)) return kExitFailure;
    if (c.run) {
      writeLogCsv(c.run->log, dir + "/log.csv");
      writeMetricsJson(*c.run, r.options, dir + "/metrics.json");
    } else if (c.sweep) {
      writeSweepMetricsJson(*c.sweep, r.options, dir + "/metrics.json");
      writeSweepCsv(*c.sweep, dir + "/sweep.csv");
      if (c.sweep->worst_run) writeLogCsv(c.sweep->worst_run->log, dir + "/log.csv");
    }
  }
  writeCompareJson(r, out + "/compare.json");
  writeCompareCsv(r, out + "/compare.csv");

  const std::string delay =
      r.options.delay_s > 0.0 ? " (delay " + std::to_string(std::lround(a.delay_ms)) + " ms)" : "";
  std::printf("%s%s%s\n", r.scenario.c_str(), r.options.noise ? " (noise)" : "", delay.c_str());
  std::printf("%s", formatCompareTable(r).c_str());
  std::printf("-> %s/compare.json, %s/compare.csv\n", out.c_str(), out.c_str());
  return kExitOk;
}

}  // namespace

Command addCompareCommand(CLI::App& parent) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* app = parent.add_subcommand(
      "compare",
      "Fly one scenario with several controllers; print the metrics side by side and write "
      "DIR/compare.json and DIR/compare.csv");
  app->add_option("scenario", args->scenario, "Scenario name (see `so3nmpc list`)")->required();
  app->add_option("--controllers", args->controllers, "Comma-separated controller names")
      ->delimiter(',')
      ->capture_default_str();
  addControllerConfigOptions(app, &args->configs);
  app->add_option("--vehicle", args->vehicle,
                  "Vehicle YAML file (default: the paper's AscTec Firefly)");
  app->add_option("--out", args->out, "Output directory (default: out/compare_SCENARIO)");
  app->add_option("--seed", args->seed, "Seed of the sensor noise (and the sweep's cases)")
      ->capture_default_str();
  app->add_option("--duration", args->duration_s,
                  "Simulated time [s] (default: the scenario's; the sweep: per case after the "
                  "attitude is set)")
      ->check(CLI::Range(0.001, 1e6));
  app->add_flag("--noise", args->noise, "Add typical state-estimate noise");
  app->add_option("--delay-ms", args->delay_ms, "State-estimate delay [ms]")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app->add_option("--count", args->sweep_count, "attitude_sweep only: random attitudes")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  return {app, [args] { return compareCommand(*args); }};
}

}  // namespace so3nmpc::cli
