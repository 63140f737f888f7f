// so3nmpc bench: how long the NMPC's real-time iteration takes on this machine. For every
// horizon N and QP solver, the RtiSolver of the NMPC attitude controller (built from the NMPC
// YAML, with N and the QP solver overridden) flies closed-loop recoveries to level hover on its
// own prediction model, one shooting interval per step, from four starts in turn: hover (with
// small random rate kicks), 30, 90 and 180 deg of tilt. prepare() and feedback() are timed
// separately in thread CPU time, so a preemption by another process does not count.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"
#include "so3nmpc/io/nmpc_config.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/nmpc/nmpc_attitude_controller.hpp"
#include "so3nmpc/nmpc/rti_solver.hpp"

namespace so3nmpc::cli {

namespace {

struct BenchArgs {
  std::vector<int> intervals = {5, 10, 20, 40};
  std::vector<std::string> qp = {"condensing", "riccati"};
  int steps = 400;
  std::string vehicle;
  std::string config;
  std::string json;
};

/// Start tilts of the closed-loop runs [deg], flown one after the other.
constexpr double kStartTiltsDeg[] = {0.0, 30.0, 90.0, 180.0};

double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

/// Median, 99th percentile (nearest rank) and maximum [us] of samples [s].
struct Summary {
  double median = 0.0, p99 = 0.0, max = 0.0;
};

Summary summarise(std::vector<double> s) {
  Summary r;
  if (s.empty()) return r;
  std::sort(s.begin(), s.end());
  const auto rank = [&](double q) {
    const std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(s.size())));
    return s[std::min(s.size(), std::max<std::size_t>(i, 1)) - 1] * 1e6;
  };
  const std::size_t n = s.size();
  r.median = (n % 2 == 1 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2])) * 1e6;
  r.p99 = rank(0.99);
  r.max = s.back() * 1e6;
  return r;
}

struct Case {
  std::string qp;
  int N = 0;
  Summary prepare, feedback, total;
  double mean_qp_iterations = 0.0;
  int max_qp_iterations = 0;
  int fallback_steps = 0;  ///< steps whose command was the RTI's fallback (no usable QP)
};

Case runCase(const Vehicle& vehicle, const nmpc::NmpcControllerSettings& base,
             const std::string& qp, int N, int steps) {
  ocp::OcpSettings os = base.ocp;
  os.num_intervals = N;
  const std::string err = ocp::validate(os);
  if (!err.empty()) throw std::invalid_argument("--intervals " + std::to_string(N) + ": " + err);
  const ocp::AttitudeOcp ocp(vehicle, os);
  nmpc::RtiSettings rs = base.rti;
  rs.qp_solver = qp;
  nmpc::RtiSolver solver(ocp, rs);
  const ocp::NodeParams hover = ocp.hoverParams(vehicle.mass() * kGravity);
  for (int k = 0; k <= N; ++k) solver.setNodeParams(k, hover);

  std::mt19937 rng(7);
  std::normal_distribution<double> kick(0.0, 0.02);  // rad/s per step while hovering
  std::vector<double> prep, feed, total;
  prep.reserve(static_cast<std::size_t>(steps));
  feed.reserve(static_cast<std::size_t>(steps));
  total.reserve(static_cast<std::size_t>(steps));
  Case c;
  c.qp = qp;
  c.N = N;
  long iterations = 0;
  const int runs = static_cast<int>(std::size(kStartTiltsDeg));
  Vec12 x;
  RotorVec u;
  for (int step = 0; step < steps; ++step) {
    const int run = step * runs / steps;
    const bool first_of_run = step == 0 || (step - 1) * runs / steps != run;
    const double tilt = kStartTiltsDeg[run] * M_PI / 180.0;
    if (first_of_run) {
      x = packAttitude(so3::exp(Vec3(tilt, 0.0, 0.0)), Vec3::Zero());
      solver.initialize(x);
    }
    const double t0 = threadCpuSeconds();
    solver.prepare();
    const double t1 = threadCpuSeconds();
    const nmpc::RtiResult& r = solver.feedback(x, &u);
    const double t2 = threadCpuSeconds();
    prep.push_back(t1 - t0);
    feed.push_back(t2 - t1);
    total.push_back(t2 - t0);
    iterations += r.qp_iterations;
    c.max_qp_iterations = std::max(c.max_qp_iterations, r.qp_iterations);
    if (r.status == ControlStatus::kFallback) ++c.fallback_steps;
    ocp.dynamics(x, u, &x);
    if (tilt == 0.0) x.tail<3>() += Vec3(kick(rng), kick(rng), kick(rng));
  }
  c.prepare = summarise(prep);
  c.feedback = summarise(feed);
  c.total = summarise(total);
  c.mean_qp_iterations = static_cast<double>(iterations) / steps;
  return c;
}

std::string loadAverage() {
  std::ifstream f("/proc/loadavg");
  double a = 0.0, b = 0.0, c = 0.0;
  if (!(f >> a >> b >> c)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f, %.2f, %.2f", a, b, c);
  return buf;
}

/// Exponent p of t ~ N^p between two horizons (the growth with N).
double growth(const Case& from, const Case& to) {
  if (from.N == to.N || from.total.median <= 0.0 || to.total.median <= 0.0) return NAN;
  return std::log(to.total.median / from.total.median) /
         std::log(static_cast<double>(to.N) / from.N);
}

void writeSummary(std::FILE* f, const char* name, const Summary& s, bool comma) {
  std::fprintf(f, "      \"%s\": {\"median\": %.3f, \"p99\": %.3f, \"max\": %.3f}%s\n", name,
               s.median, s.p99, s.max, comma ? "," : "");
}

void writeJson(const std::string& path, const BenchArgs& a, const std::string& vehicle_name,
               const std::string& load, const std::vector<Case>& cases) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write --json file '" + path + "'");
  std::fprintf(f, "{\n  \"vehicle\": \"%s\",\n  \"steps\": %d,\n", vehicle_name.c_str(), a.steps);
  std::fprintf(f, "  \"clock\": \"thread_cpu\",\n  \"unit\": \"us\",\n");
  std::fprintf(f, "  \"start_tilts_deg\": [0, 30, 90, 180],\n");
  std::fprintf(f, "  \"load_average\": \"%s\",\n  \"results\": [\n", load.c_str());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    std::fprintf(f, "    {\n      \"qp\": \"%s\",\n      \"N\": %d,\n", c.qp.c_str(), c.N);
    writeSummary(f, "prepare_us", c.prepare, true);
    writeSummary(f, "feedback_us", c.feedback, true);
    writeSummary(f, "total_us", c.total, true);
    std::fprintf(f, "      \"mean_qp_iterations\": %.3f,\n      \"max_qp_iterations\": %d,\n",
                 c.mean_qp_iterations, c.max_qp_iterations);
    std::fprintf(f, "      \"fallback_steps\": %d\n    }%s\n", c.fallback_steps,
                 i + 1 < cases.size() ? "," : "");
  }
  std::fprintf(f, "  ]\n}\n");
  const bool ok = std::fclose(f) == 0;
  if (!ok) throw std::runtime_error("cannot write --json file '" + path + "'");
}

int benchCommand(const BenchArgs& a) {
  const Vehicle vehicle(loadVehicleOrDefault(a.vehicle));
  const nmpc::NmpcControllerSettings base =
      a.config.empty() ? nmpc::NmpcControllerSettings{} : loadNmpcConfig(a.config);
  std::vector<int> horizons = a.intervals;
  std::sort(horizons.begin(), horizons.end());
  horizons.erase(std::unique(horizons.begin(), horizons.end()), horizons.end());

  const std::string load = loadAverage();
  std::printf("so3nmpc bench: %s, %d steps per case (start tilts 0, 30, 90, 180 deg), thread CPU "
              "time [us], load average %s\n",
              vehicle.params().name.c_str(), a.steps, load.c_str());
  std::printf("%-10s %4s | %27s | %27s | %27s | %6s %6s | %s\n", "qp", "N",
              "prepare med / p99 / max", "feedback med / p99 / max", "total med / p99 / max",
              "qp_it", "max_it", "growth");
  std::vector<Case> cases;
  for (const std::string& qp : a.qp) {
    const Case* previous = nullptr;
    for (int N : horizons) {
      cases.push_back(runCase(vehicle, base, qp, N, a.steps));
      const Case& c = cases.back();
      char grow[32] = "-";
      if (previous != nullptr) std::snprintf(grow, sizeof grow, "N^%.2f", growth(*previous, c));
      const std::string fallbacks =
          c.fallback_steps > 0 ? "  (" + std::to_string(c.fallback_steps) + " fallback steps)" : "";
      std::printf("%-10s %4d | %8.1f %8.1f %9.1f | %8.1f %8.1f %9.1f | %8.1f %8.1f %9.1f | "
                  "%6.2f %6d | %s%s\n",
                  qp.c_str(), N, c.prepare.median, c.prepare.p99, c.prepare.max,
                  c.feedback.median, c.feedback.p99, c.feedback.max, c.total.median, c.total.p99,
                  c.total.max, c.mean_qp_iterations, c.max_qp_iterations, grow, fallbacks.c_str());
      std::fflush(stdout);
      previous = &cases.back();
    }
  }
  if (!a.json.empty()) {
    writeJson(a.json, a, vehicle.params().name, load, cases);
    std::printf("-> %s\n", a.json.c_str());
  }
  return kExitOk;
}

}  // namespace

Command addBenchCommand(CLI::App& parent) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* app = parent.add_subcommand(
      "bench",
      "Time the NMPC's RTI prepare() and feedback() per horizon and QP solver (median, p99, max "
      "in thread CPU time, i.e. CLOCK_THREAD_CPUTIME_ID: time the process was preempted by "
      "others is not counted) over closed-loop recoveries from 0, 30, 90 and 180 deg of tilt on "
      "the prediction model");
  app->add_option("--intervals", args->intervals,
                  "Comma-separated horizons N (shooting intervals over the configured horizon)")
      ->delimiter(',')
      ->check(CLI::Range(1, ocp::kMaxIntervals))
      ->capture_default_str();
  app->add_option("--qp", args->qp, "Comma-separated QP solvers")
      ->delimiter(',')
      ->check(CLI::IsMember({"condensing", "riccati"}))
      ->capture_default_str();
  app->add_option("--steps", args->steps,
                  "Control steps per horizon and QP solver (split evenly over the four starts)")
      ->check(CLI::Range(4, 10000000))
      ->capture_default_str();
  app->add_option("--vehicle", args->vehicle,
                  "Vehicle YAML file (default: the paper's AscTec Firefly)");
  app->add_option("--config", args->config,
                  "NMPC YAML file (configs/controllers/nmpc.yaml schema; default: the built-in "
                  "defaults); --intervals and --qp override its num_intervals and qp_solver");
  app->add_option("--json", args->json, "Also write the results to this JSON file");
  return {app, [args] { return benchCommand(*args); }};
}

}  // namespace so3nmpc::cli
