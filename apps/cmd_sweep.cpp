// so3nmpc sweep: the attitude sweep with its own options (case count, rate fraction, window).
#include "cmd_sweep.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"
#include "progress_bar.hpp"
#include "so3nmpc/io/log_writer.hpp"
#include "so3nmpc/io/metrics_writer.hpp"
#include "so3nmpc/io/sweep_writer.hpp"
#include "so3nmpc/scenario/controller_factory.hpp"

namespace so3nmpc::cli {

namespace {

/// `--case N`: the case as the full sweep flies it (same initial condition, same noise seed),
/// with its whole log, to look at one failure.
int runOneCase(const SweepArgs& a, const Vehicle& vehicle, Controller& controller,
               const std::string& out) {
  const std::vector<SweepCase> cases =
      attitudeSweepCases(a.settings, vehicle.params().omega_max_rad_s, a.options.seed);
  const auto it = std::find_if(cases.begin(), cases.end(),
                               [&](const SweepCase& c) { return c.index == a.only_case; });
  if (it == cases.end()) {
    std::fprintf(stderr, "so3nmpc: error: --case %d: the sweep has cases 0..%zu\n", a.only_case,
                 cases.size() - 1);
    return kExitUsage;
  }
  ScenarioOptions o = a.options;
  o.seed = a.options.seed + static_cast<std::uint64_t>(it->index);
  RunResult run;
  const SweepCaseResult r = runSweepCase(*it, a.settings, o, vehicle, controller, &run);
  writeLogCsv(run.log, out + "/log.csv");
  writeMetricsJson(run, o, out + "/metrics.json");
  std::printf("%s/%s case %d (%s, tilt %.1f deg, rate [%.2f %.2f %.2f] rad/s): %s, altitude loss "
              "%.3f m -> %s\n",
              kAttitudeSweepName, controller.name().c_str(), it->index, it->kind.c_str(),
              std::acos(std::clamp(it->R_WB(2, 2), -1.0, 1.0)) * 180.0 / M_PI, it->omega_B.x(),
              it->omega_B.y(), it->omega_B.z(), r.success ? "success" : r.failure.c_str(),
              r.metrics.altitude_loss_m, out.c_str());
  return kExitOk;
}

}  // namespace

int runSweep(const SweepArgs& a) {
  const std::string err = validate(a.settings);
  if (!err.empty()) throw std::invalid_argument("attitude_sweep: " + err);
  const Vehicle vehicle(loadVehicleOrDefault(a.vehicle));
  const std::unique_ptr<Controller> controller = makeController(a.controller, vehicle, loadControllerConfig(a.configs));
  // One case goes to a folder of its own by default, so it does not overwrite a whole sweep's.
  const std::string out =
      !a.out.empty()      ? a.out
      : a.only_case >= 0 ? std::string("out/") + kAttitudeSweepName + "_" + a.controller +
                               "_case" + std::to_string(a.only_case)
                         : std::string("out/") + kAttitudeSweepName + "_" + a.controller;
  const int cases = a.settings.random_cases + (a.settings.include_half_turns ? 3 : 0);
  if (a.only_case >= cases) {
    std::fprintf(stderr, "so3nmpc: error: --case %d: the sweep has cases 0..%d\n", a.only_case,
                 cases - 1);
    return kExitUsage;
  }
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    std::fprintf(stderr, "so3nmpc: error: cannot create output directory '%s': %s\n", out.c_str(),
                 ec.message().c_str());
    return kExitFailure;
  }

  if (a.only_case >= 0) return runOneCase(a, vehicle, *controller, out);

  ProgressBar bar(std::string(kAttitudeSweepName) + "/" + a.controller);
  const SweepProgress progress = [&](int done, int total, int failed) {
    bar.update(static_cast<double>(done) / total, std::to_string(done) + "/" +
                                                      std::to_string(total) + " cases, " +
                                                      std::to_string(failed) + " failed");
  };
  const SweepResult r = runAttitudeSweep(a.settings, a.options, vehicle, *controller, progress);
  bar.finish();

  writeSweepMetricsJson(r, a.options, out + "/metrics.json");
  writeSweepCsv(r, out + "/sweep.csv");
  if (r.worst_run) {
    writeLogCsv(r.worst_run->log, out + "/log.csv");
    writeMetricsJson(*r.worst_run, a.options, out + "/worst_case_metrics.json");
  }
  double worst_loss = 0.0;
  for (const SweepCaseResult& c : r.cases)
    worst_loss = std::max(worst_loss, c.metrics.altitude_loss_m);
  std::printf(
      "%s/%s: %d/%zu cases back to level hover (success_rate %.4f), worst altitude loss %.3f m, "
      "solve median %.1f us (p99 %.1f, max %.1f), %.1f s wall -> %s\n",
      kAttitudeSweepName, r.controller.c_str(), r.successes, r.cases.size(), r.success_rate,
      worst_loss, r.solve_time_us.median, r.solve_time_us.p99, r.solve_time_us.max, r.wall_time_s,
      out.c_str());
  int shown = 0;
  for (const SweepCaseResult& c : r.cases) {
    if (c.success) continue;
    if (++shown > 10) {
      std::printf("  ... (all failures in %s/sweep.csv)\n", out.c_str());
      break;
    }
    std::printf("  case %d (%s): %s\n", c.initial.index, c.initial.kind.c_str(), c.failure.c_str());
  }
  return kExitOk;
}

Command addSweepCommand(CLI::App& parent) {
  auto args = std::make_shared<SweepArgs>();
  auto delay_ms = std::make_shared<double>(0.0);
  CLI::App* app = parent.add_subcommand(
      "sweep",
      "The attitude sweep: recover from many attitudes and rates; write DIR/metrics.json "
      "(success_rate), DIR/sweep.csv and DIR/log.csv (the worst case)");
  app->add_option("--controller", args->controller, "Controller name (see `so3nmpc list`)")
      ->capture_default_str();
  app->add_option("--count", args->settings.random_cases,
                  "Random attitudes (the three exact half-turns come on top)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  app->add_option("--case", args->only_case,
                  "Fly only case N (its index in sweep.csv) and write its full log")
      ->check(CLI::Range(0, 2000000));
  app->add_flag("!--no-half-turns", args->settings.include_half_turns,
                "Leave out the exact 180 deg cases");
  app->add_option("--rate-fraction", args->settings.rate_fraction,
                  "Initial rates up to this fraction of the rate limit")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app->add_option("--window", args->settings.recovery_window_s,
                  "Simulated time after the attitude is set [s]")
      ->check(CLI::Range(0.001, 3600.0))
      ->capture_default_str();
  // A higher start measures the altitude each case takes (a crash from 5 m only says "more").
  app->add_option_function<double>(
         "--hover-altitude", [args](double z) { args->settings.hover_W.z() = z; },
         "Altitude of the hover the cases start from [m]")
      ->check(CLI::Range(0.1, 10000.0))
      ->default_str("5");
  addControllerConfigOptions(app, &args->configs);
  app->add_option("--vehicle", args->vehicle,
                  "Vehicle YAML file (default: the paper's AscTec Firefly)");
  app->add_option("--out", args->out, "Output directory (default: out/attitude_sweep_CONTROLLER)");
  app->add_option("--seed", args->options.seed, "Seed of the cases and the sensor noise")
      ->capture_default_str();
  app->add_flag("--noise", args->options.noise, "Add typical state-estimate noise");
  app->add_option("--delay-ms", *delay_ms, "State-estimate delay [ms]")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  return {app, [args, delay_ms] {
            args->options.delay_s = *delay_ms * 1e-3;
            return runSweep(*args);
          }};
}

}  // namespace so3nmpc::cli
