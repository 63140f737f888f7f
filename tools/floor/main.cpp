// so3nmpc_floor: the least altitude a vehicle can lose recovering to level from one initial
// attitude and body rate at hover (a local optimum, so an upper bound on the true floor).
// The C++ counterpart of tools/recovery_floor.py (same model), by multiple shooting and Ipopt.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "floor_model.hpp"
#include "floor_nlp.hpp"

using namespace so3floor;

namespace {

struct Case {
  int index = -1;
  Eigen::Vector4d q = Eigen::Vector4d(1, 0, 0, 0);
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  std::string sweep_loss, crashed;
};

std::vector<Case> readSweep(const std::string& path, const std::vector<int>& want, bool crashed) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> hdr = splitCsv(line);
  auto col = [&](const char* name) {
    const auto it = std::find(hdr.begin(), hdr.end(), name);
    if (it == hdr.end()) throw std::runtime_error(path + ": no column " + name);
    return static_cast<std::size_t>(it - hdr.begin());
  };
  const std::size_t ci = col("index"), cq[4] = {col("q_w"), col("q_x"), col("q_y"), col("q_z")},
                    cw[3] = {col("omega_x_rad_s"), col("omega_y_rad_s"), col("omega_z_rad_s")},
                    cc = col("crashed"), cl = col("altitude_loss_m");
  std::map<int, Case> rows;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::vector<std::string> f = splitCsv(line);
    if (f.size() != hdr.size())
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " +
                               std::to_string(f.size()) + " fields, the header has " +
                               std::to_string(hdr.size()));
    Case c;
    c.index = std::stoi(f[ci]);
    for (int i = 0; i < 4; ++i) c.q(i) = std::stod(f[cq[i]]);
    for (int i = 0; i < 3; ++i) c.w(i) = std::stod(f[cw[i]]);
    c.crashed = f[cc];
    c.sweep_loss = f[cl];
    rows[c.index] = c;
  }
  std::vector<Case> out;
  if (crashed) {
    for (const auto& [i, c] : rows)
      if (c.crashed == "1") out.push_back(c);
  }
  for (int i : want) {
    const auto it = rows.find(i);
    if (it == rows.end()) throw std::runtime_error(path + ": no row with index " + std::to_string(i));
    out.push_back(it->second);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"so3nmpc_floor: least altitude loss of a recovery to level (multiple shooting, Ipopt)"};
  std::string vehicle = SO3NMPC_DEFAULT_VEHICLE;
  std::vector<double> quat, omega;
  std::string sweep_csv, guess_log, csv_out;
  std::vector<int> cases;
  bool crashed = false, verbose = false, no_lag = false;
  FloorSettings set;
  SolveOptions opt;
  double start_alt = 5.0;
  int starts = 3;
  app.add_option("--vehicle", vehicle, "Vehicle YAML")->check(CLI::ExistingFile);
  auto* oq = app.add_option("--quat", quat, "Initial attitude W X Y Z (body to world)")->expected(4);
  app.add_option("--omega", omega, "Initial body rate WX WY WZ [rad/s]")->expected(3)->needs(oq);
  auto* os = app.add_option("--sweep-csv", sweep_csv, "Take cases from this sweep.csv")->excludes(oq);
  app.add_option("--case", cases, "Row index in --sweep-csv (repeatable)")->needs(os);
  app.add_flag("--crashed", crashed, "Every row of --sweep-csv with crashed == 1")->needs(os);
  app.add_option("--duration", set.duration, "Horizon [s]")->capture_default_str();
  app.add_option("--dt", set.dt, "Command interval [s]")->capture_default_str();
  app.add_option("--start-altitude", start_alt, "Hover altitude [m] for the verdict")->capture_default_str();
  app.add_flag("--yaw-free-end", set.yaw_free_end, "End condition on (w_x, w_y) only");
  app.add_flag("--no-lag", no_lag, "Ideal rotors");
  app.add_option("--guess-log", guess_log, "Simulator log.csv: its commands from t >= 0.5 s as a guess")
      ->check(CLI::ExistingFile);
  app.add_option("--starts", starts, "Feedback-law guesses to start Ipopt from (best ranked)")->capture_default_str();
  app.add_option("--max-iter", opt.max_iter, "Ipopt iterations per start")->capture_default_str();
  app.add_option("--retries", opt.retries, "Restart rounds when no start ends feasible")->capture_default_str();
  app.add_option("--max-time", opt.max_cpu_s, "Ipopt CPU seconds per start")->capture_default_str();
  app.add_option("--csv", csv_out, "Write the result rows here");
  std::string save;
  app.add_option("--save", save,
                 "Write the reported schedule (per interval: t, commands) to this CSV; with several "
                 "cases, CASE in the name is replaced by the case index");
  app.add_flag("-v,--verbose", verbose, "Per start: guess, Ipopt progress, result");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help or the parse error
    return code == 0 ? 0 : 2;      // usage errors exit 2, as the so3nmpc CLI's
  }
  set.no_lag = no_lag;
  opt.verbose = verbose;
  if (!(std::isfinite(set.dt) && set.dt >= 0.001) || !(std::isfinite(set.duration) && set.duration >= set.dt)) {
    std::fprintf(stderr, "so3nmpc_floor: error: --dt must be >= 0.001 s and --duration >= --dt (got %g, %g)\n",
                 set.dt, set.duration);
    return 2;
  }
  if (starts < 1 && guess_log.empty()) {
    std::fprintf(stderr, "so3nmpc_floor: error: --starts must be >= 1 without --guess-log (got %d)\n", starts);
    return 2;
  }

  std::vector<Case> cases_to_solve;
  try {
    if (!sweep_csv.empty()) {
      if (cases.empty() && !crashed) throw std::runtime_error("--sweep-csv needs --case or --crashed");
      cases_to_solve = readSweep(sweep_csv, cases, crashed);
    } else if (quat.size() == 4) {
      Case c;
      c.q = Eigen::Vector4d(quat[0], quat[1], quat[2], quat[3]);
      if (omega.size() == 3) c.w = Eigen::Vector3d(omega[0], omega[1], omega[2]);
      cases_to_solve.push_back(c);
    } else {
      throw std::runtime_error("give --quat (and --omega) or --sweep-csv with --case / --crashed");
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "so3nmpc_floor: error: %s\n", e.what());
    return 2;
  }

  FloorVehicle veh;
  try {
    veh = loadFloorVehicle(vehicle);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "so3nmpc_floor: error: %s: %s\n", vehicle.c_str(), e.what());
    return 2;
  }
  const FloorModel model(veh, set);
  std::printf("# %s, horizon %.2f s (N %d), dt %.0f ms, %s end, %d feedback starts%s\n", veh.name.c_str(),
              model.N() * model.dt(), model.N(), model.dt() * 1e3, set.yaw_free_end ? "yaw-free" : "full-rate",
              starts, guess_log.empty() ? "" : " + log");
  std::printf("%5s %7s %6s %6s %8s %8s %9s  %-34s %-28s %5s %6s\n", "case", "tilt", "|w0|", "w_z",
              "loss_m", "L_nlp", "fwd_viol", "guess", "ipopt", "iter", "sec");
  std::fflush(stdout);

  std::ofstream csv;
  if (!csv_out.empty()) {
    csv.open(csv_out);
    csv << "case,tilt_deg,omega_norm_rad_s,omega_z_rad_s,loss_m,loss_nlp_m,loss_substep_m,"
           "fwd_end_violation,feasible,guess,ipopt_status,iterations,seconds,starts_feasible,"
           "sweep_altitude_loss_m,sweep_crashed\n";
  }
  bool all_ok = true;
  for (const Case& c : cases_to_solve) {
    const auto t0 = std::chrono::steady_clock::now();
    const Eigen::VectorXd x0 = model.initialState(c.q, c.w);
    const double tilt = std::acos(std::clamp(x0(2), -1.0, 1.0)) * 180.0 / M_PI;
    std::vector<Guess> extra;
    if (!guess_log.empty()) {
      try {
        extra.push_back(logGuess(model, x0, guess_log));
      } catch (const std::exception& e) {
        std::fprintf(stderr, "so3nmpc_floor: error: %s\n", e.what());
        return 2;
      }
    }
    if (verbose) std::printf("  case %d\n", c.index);
    const CaseResult r = solveCase(model, x0, selectGuesses(model, x0, starts, extra), opt);
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool ok = r.ok;
    const std::string& status = r.status;
    const std::string& guess = r.guess;
    const double loss = r.loss, L = r.L, loss_sub = r.loss_sub, fviol = r.fwd_end_violation;
    const int iters = r.iterations, nfeas = r.feasible_runs;
    all_ok = all_ok && ok;
    if (!save.empty() && ok) {
      std::string path = save;
      const std::size_t at = path.find("CASE");
      if (at != std::string::npos) path.replace(at, 4, std::to_string(c.index));
      std::ofstream so(path);
      so << "t_s";
      for (int i = 0; i < model.n(); ++i) so << ",cmd_" << i << "_N";
      so << "\n";
      char b[64];
      for (int k = 0; k < model.N(); ++k) {
        std::snprintf(b, sizeof b, "%.4f", k * model.dt());
        so << b;
        for (int i = 0; i < model.n(); ++i) {
          std::snprintf(b, sizeof b, ",%.17g", r.U(k, i));
          so << b;
        }
        so << "\n";
      }
    }
    std::printf("%5d %7.2f %6.2f %6.2f %8.3f %8.3f %9.1e  %-34s %-28s %5d %6.1f%s\n", c.index, tilt,
                c.w.norm(), c.w(2), loss, L, fviol, guess.c_str(), status.c_str(), iters, secs,
                !ok ? "  no feasible schedule found (a local solver: not a proof there is none)"
                    : (fviol > 1e-4 ? "  (forward pass violates the end constraints)"
                                    : (loss < start_alt ? "  recoverable" : "")));
    std::fflush(stdout);
    if (csv.is_open()) {
      char buf[512];
      std::snprintf(buf, sizeof buf, "%d,%.4f,%.4f,%.4f,%.6f,%.6f,%.6f,%.3e,%d,\"%s\",%s,%d,%.2f,%d,%s,%s\n",
                    c.index, tilt, c.w.norm(), c.w(2), loss, L, loss_sub, fviol, ok ? 1 : 0, guess.c_str(),
                    status.c_str(), iters, secs, nfeas, c.sweep_loss.c_str(), c.crashed.c_str());
      csv << buf;
      csv.flush();
    }
  }
  return all_ok ? 0 : 1;
}
