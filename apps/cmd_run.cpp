// so3nmpc run SCENARIO: flies one scenario, writes DIR/log.csv and DIR/metrics.json and
// prints a one-line summary.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "cli_common.hpp"
#include "controller_config_options.hpp"
#include "cmd_sweep.hpp"
#include "commands.hpp"
#include "so3nmpc/io/log_writer.hpp"
#include "so3nmpc/io/metrics_writer.hpp"
#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/registry.hpp"
#include "so3nmpc/scenario/runner.hpp"

namespace so3nmpc::cli {

namespace {

struct RunArgs {
  std::string scenario;
  std::string controller = "geometric";
  std::string vehicle;
  std::string out;
  std::uint64_t seed = 1;
  std::optional<double> duration_s;
  bool noise = false;
  double delay_ms = 0.0;
  ControllerConfigPaths configs;
};

/// A number check with a message in the option's units (CLI11's own range check prints the
/// whole double range).
CLI::Validator numberIn(double lo, double hi, bool lo_open, const std::string& unit) {
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        std::size_t used = 0;
        double v = 0.0;
        try {
          v = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size() || !std::isfinite(v))
          return "expected a number of " + unit + ", got '" + text + "'";
        if ((lo_open ? v <= lo : v < lo) || v > hi) {
          std::ostringstream e;
          e << "must be in " << (lo_open ? "(" : "[") << lo << ", " << hi << "] " << unit
            << ", got " << text;
          return e.str();
        }
        return "";
      },
      unit);
}

std::string fmtOptional(double v, const char* format) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

int runCommand(const RunArgs& a) {
  ScenarioOptions options;
  options.duration_s = a.duration_s;
  options.seed = a.seed;
  options.noise = a.noise;
  options.delay_s = a.delay_ms * 1e-3;
  // The sweep is a batch of runs with its own files (cmd_sweep.cpp).
  if (a.scenario == kAttitudeSweepName)
    return runSweep({a.controller, a.vehicle, a.out, options, {}, a.configs});
  // Names first: a typo should not wait for a file to load.
  const Scenario scenario = makeScenario(a.scenario, options);
  const Vehicle vehicle(loadVehicleOrDefault(a.vehicle));
  const std::unique_ptr<Controller> controller = makeController(a.controller, vehicle, loadControllerConfig(a.configs));

  const std::string out = a.out.empty() ? "out/" + a.scenario + "_" + a.controller : a.out;
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::fprintf(stderr, "so3nmpc: error: cannot create output directory '%s': %s\n", out.c_str(),
                 ec.message().c_str());
    return kExitFailure;
  }

  ProgressLine progress(a.scenario + "/" + a.controller, scenario.duration_s);
  RunOptions run_options;
  if (progress.enabled()) run_options.progress = [&](double t, double) { progress.update(t); };
  const RunResult r = runScenario(scenario, vehicle, *controller, run_options);
  progress.finish();

  const std::string log_path = out + "/log.csv";
  const std::string metrics_path = out + "/metrics.json";
  writeLogCsv(r.log, log_path);
  writeMetricsJson(r, options, metrics_path);

  const Metrics& m = r.metrics;
  std::string extra;
  if (m.overshoot_fraction) extra += "  overshoot " + fmtOptional(100.0 * *m.overshoot_fraction, "%.1f") + " %";
  if (m.settling_time_s) extra += "  settling " + fmtOptional(*m.settling_time_s, "%.2f") + " s";
  std::printf(
      "%s/%s: %.2f s, rms %.4f m, max %.4f m, heading rms %.4f rad, alt loss %.3f m, recovery "
      "%s s%s, solve median %.1f us (p99 %.1f, max %.1f), %s -> %s\n",
      r.scenario.c_str(), r.controller.c_str(), m.duration_s, m.rms_position_error_m,
      m.max_position_error_m, m.rms_heading_error_rad, m.altitude_loss_m,
      fmtOptional(m.recovery_time_s, "%.2f").c_str(), extra.c_str(), m.solve_time_us.median,
      m.solve_time_us.p99, m.solve_time_us.max, m.crashed ? "CRASHED" : "no crash", out.c_str());
  if (m.command_violations > 0) {
    std::fprintf(stderr, "so3nmpc: warning: %d controller commands were non-finite or out of bounds\n",
                 m.command_violations);
  }
  return kExitOk;
}

}  // namespace

Command addRunCommand(CLI::App& parent) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* app = parent.add_subcommand(
      "run", "Fly one scenario; write DIR/log.csv and DIR/metrics.json");
  app->add_option("scenario", args->scenario, "Scenario name (see `so3nmpc list`)")->required();
  app->add_option("--controller", args->controller, "Controller name (see `so3nmpc list`)")
      ->capture_default_str();
  addControllerConfigOptions(app, &args->configs);
  app->add_option("--vehicle", args->vehicle,
                  "Vehicle YAML file (default: the paper's AscTec Firefly)");
  app->add_option("--out", args->out, "Output directory (default: out/SCENARIO_CONTROLLER)");
  app->add_option("--seed", args->seed, "Seed of the sensor noise")->capture_default_str();
  app->add_option("--duration", args->duration_s, "Simulated time [s] (default: the scenario's)")
      ->check(numberIn(0.0, 1e6, true, "seconds"));
  app->add_flag("--noise", args->noise, "Add typical state-estimate noise");
  app->add_option("--delay-ms", args->delay_ms, "State-estimate delay [ms]")
      ->check(numberIn(0.0, 1000.0, false, "milliseconds"))
      ->capture_default_str();
  return {app, [args] { return runCommand(*args); }};
}

}  // namespace so3nmpc::cli
