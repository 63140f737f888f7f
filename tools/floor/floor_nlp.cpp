#include "floor_nlp.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace so3floor {

using Ipopt::Index;
using Ipopt::Number;

namespace {

constexpr double kInf = 2e19;

class FloorNlp final : public Ipopt::TNLP {
 public:
  FloorNlp(const FloorModel& m, const Eigen::VectorXd& x0, const FloorModel::Rollout& guess_roll,
           const Eigen::MatrixXd& U, const SolveOptions& opt)
      : m_(m), x0_(x0), roll_(guess_roll), U_(U), opt_(opt) {
    nx_ = m.nx();
    nu_ = m.n();
    N_ = m.N();
    // Sparsity of one interval's block, row by row.
    for (int r = 0; r < nx_; ++r) {
      std::vector<int> cols;
      for (int c = 0; c < nx_ + nu_; ++c)
        if (m.structural(r, c)) cols.push_back(c);
      pattern_.push_back(cols);
      per_interval_ += static_cast<int>(cols.size()) + 1;
    }
    end_w_ = m.settings().yaw_free_end ? 2 : 3;
  }

  int xi(int k) const { return k * (nx_ + nu_); }
  int ui(int k) const { return k * (nx_ + nu_) + nx_; }
  int Li() const { return N_ * (nx_ + nu_) + nx_; }
  int nvar() const { return Li() + 1; }
  int ncon() const { return N_ * nx_ + N_ + 3; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& style) override {
    n = nvar();
    m = ncon();
    nnz_jac_g = N_ * per_interval_ + 2 * N_ + 1 + end_w_ + 1;
    nnz_h_lag = 0;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = -kInf;
      x_u[i] = kInf;
    }
    for (int i = 0; i < nx_; ++i) x_l[i] = x_u[i] = x0_(i);
    const double fmin = m_.vehicle().fmin, fmax = m_.vehicle().fmax;
    for (int k = 0; k < N_; ++k)
      for (int j = 0; j < nu_; ++j) {
        x_l[ui(k) + j] = fmin;
        x_u[ui(k) + j] = fmax;
      }
    x_l[Li()] = 0.0;
    for (int r = 0; r < N_ * nx_; ++r) g_l[r] = g_u[r] = 0.0;
    for (int k = 0; k < N_; ++k) {
      g_l[N_ * nx_ + k] = 0.0;
      g_u[N_ * nx_ + k] = kInf;
    }
    const int e = N_ * nx_ + N_;
    g_l[e] = kLevel;
    g_u[e] = kInf;
    g_l[e + 1] = -kInf;
    g_u[e + 1] = kRate2;
    g_l[e + 2] = 0.0;
    g_u[e + 2] = kInf;
    return true;
  }

  bool get_starting_point(Index, bool, Number* z, bool, Number*, Number*, Index, bool, Number*) override {
    for (int k = 0; k <= N_; ++k) {
      for (int i = 0; i < nx_; ++i) z[xi(k) + i] = roll_.xs[static_cast<std::size_t>(k)](i);
      if (k < N_)
        for (int j = 0; j < nu_; ++j) z[ui(k) + j] = U_(k, j);
    }
    z[Li()] = std::max(0.0, -roll_.zmin_nodes) + 1e-2;
    return true;
  }

  bool eval_f(Index, const Number* z, bool, Number& f) override {
    f = z[Li()];
    return true;
  }

  bool eval_grad_f(Index n, const Number*, bool, Number* g) override {
    std::fill(g, g + n, 0.0);
    g[Li()] = 1.0;
    return true;
  }

  bool eval_g(Index, const Number* z, bool, Index, Number* g) override {
    double xn[32];
    for (int k = 0; k < N_; ++k) {
      m_.step(z + xi(k), z + ui(k), xn);
      for (int i = 0; i < nx_; ++i) g[nx_ * k + i] = z[xi(k + 1) + i] - xn[i];
    }
    for (int k = 1; k <= N_; ++k) g[N_ * nx_ + k - 1] = z[xi(k) + 6] + z[Li()];
    const int e = N_ * nx_ + N_;
    const Number* xN = z + xi(N_);
    g[e] = xN[2];
    double w2 = 0.0;
    for (int j = 0; j < end_w_; ++j) w2 += xN[3 + j] * xN[3 + j];
    g[e + 1] = w2;
    g[e + 2] = xN[7];
    return true;
  }

  bool eval_jac_g(Index, const Number* z, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* v) override {
    Index e = 0;
    Eigen::MatrixXd A, B;
    for (int k = 0; k < N_; ++k) {
      if (v) m_.jacobian(z + xi(k), z + ui(k), &A, &B, opt_.fd_rel);
      for (int r = 0; r < nx_; ++r) {
        for (int c : pattern_[static_cast<std::size_t>(r)]) {
          if (v) {
            v[e] = c < nx_ ? -A(r, c) : -B(r, c - nx_);
          } else {
            iRow[e] = nx_ * k + r;
            jCol[e] = c < nx_ ? xi(k) + c : ui(k) + (c - nx_);
          }
          ++e;
        }
        if (v) {
          v[e] = 1.0;
        } else {
          iRow[e] = nx_ * k + r;
          jCol[e] = xi(k + 1) + r;
        }
        ++e;
      }
    }
    for (int k = 1; k <= N_; ++k) {
      const Index row = N_ * nx_ + k - 1;
      if (v) {
        v[e] = 1.0;
        v[e + 1] = 1.0;
      } else {
        iRow[e] = row;
        jCol[e] = xi(k) + 6;
        iRow[e + 1] = row;
        jCol[e + 1] = Li();
      }
      e += 2;
    }
    const Index row = N_ * nx_ + N_;
    const int xN = xi(N_);
    if (v) v[e] = 1.0; else { iRow[e] = row; jCol[e] = xN + 2; }
    ++e;
    for (int j = 0; j < end_w_; ++j, ++e) {
      if (v) v[e] = 2.0 * z[xN + 3 + j]; else { iRow[e] = row + 1; jCol[e] = xN + 3 + j; }
    }
    if (v) v[e] = 1.0; else { iRow[e] = row + 2; jCol[e] = xN + 7; }
    ++e;
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj_value, Number inf_pr,
                             Number inf_du, Number, Number, Number, Number, Number, Index,
                             const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    if (opt_.verbose && iter % 50 == 0)
      std::printf("    iter %4d  L %.4f  inf_pr %.2e  inf_du %.2e\n", static_cast<int>(iter), obj_value,
                  inf_pr, inf_du);
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* z, const Number*,
                         const Number*, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    sol_.assign(z, z + n);
  }

  std::vector<double> sol_;
  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;

 private:
  const FloorModel& m_;
  Eigen::VectorXd x0_;
  FloorModel::Rollout roll_;
  Eigen::MatrixXd U_;
  SolveOptions opt_;
  int nx_ = 0, nu_ = 0, N_ = 0, per_interval_ = 0, end_w_ = 3;
  std::vector<std::vector<int>> pattern_;
};

}  // namespace

const char* ipoptStatusName(int s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    default: return "Ipopt_Error";
  }
}

double nlpViolation(const FloorModel& model, const Eigen::VectorXd& x0, const std::vector<double>& z) {
  const int nx = model.nx(), nu = model.n(), N = model.N();
  auto xi = [&](int k) { return k * (nx + nu); };
  const int Li = N * (nx + nu) + nx;
  double viol = 0.0;
  for (int i = 0; i < nx; ++i) viol = std::max(viol, std::abs(z[static_cast<std::size_t>(i)] - x0(i)));
  const double fmin = model.vehicle().fmin, fmax = model.vehicle().fmax;
  double xn[32];
  const double L = z[static_cast<std::size_t>(Li)];
  viol = std::max(viol, -L);
  for (int k = 0; k < N; ++k) {
    const double* xk = z.data() + xi(k);
    const double* uk = xk + nx;
    for (int j = 0; j < nu; ++j) viol = std::max({viol, fmin - uk[j], uk[j] - fmax});
    model.step(xk, uk, xn);
    const double* x1 = z.data() + xi(k + 1);
    for (int i = 0; i < nx; ++i) viol = std::max(viol, std::abs(x1[i] - xn[i]));
    viol = std::max(viol, -(x1[6] + L));
  }
  Eigen::VectorXd xN = Eigen::Map<const Eigen::VectorXd>(z.data() + xi(N), nx);
  return std::max(viol, model.endViolation(xN));
}

RunResult solveFrom(const FloorModel& model, const Eigen::VectorXd& x0, const Guess& g,
                    const SolveOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  RunResult res;
  res.guess = g.name;
  const FloorModel::Rollout roll = model.simulate(x0, g.U);
  res.guess_loss = -roll.zmin_nodes;
  res.guess_violation = model.endViolation(roll.x_end);

  Ipopt::SmartPtr<FloorNlp> nlp = new FloorNlp(model, x0, roll, g.U, opt);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetNumericValue("tol", opt.tol);
  app->Options()->SetNumericValue("constr_viol_tol", opt.constr_viol_tol);
  app->Options()->SetNumericValue("acceptable_tol", 1e-4);
  app->Options()->SetNumericValue("acceptable_constr_viol_tol", opt.constr_viol_tol);
  app->Options()->SetIntegerValue("acceptable_iter", 10);
  app->Options()->SetIntegerValue("max_iter", opt.max_iter);
  app->Options()->SetNumericValue("max_cpu_time", opt.max_cpu_s);
  app->Options()->SetIntegerValue("print_level", opt.print_level);
  app->Options()->SetStringValue("sb", "yes");
  app->Initialize();
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::GetRawPtr(nlp));
  res.status = static_cast<int>(st);
  res.status_name = ipoptStatusName(res.status);
  if (Ipopt::IsValid(app->Statistics())) res.iterations = app->Statistics()->IterationCount();

  const int nx = model.nx(), nu = model.n(), N = model.N();
  res.U = g.U;
  if (static_cast<int>(nlp->sol_.size()) == N * (nx + nu) + nx + 1) {
    const std::vector<double>& z = nlp->sol_;
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < nu; ++j) res.U(k, j) = z[static_cast<std::size_t>(k * (nx + nu) + nx + j)];
    res.L = z.back();
    res.violation = nlpViolation(model, x0, z);
  } else {
    res.L = res.guess_loss;
    res.violation = res.guess_violation;
  }
  res.feasible = res.violation < opt.feas_tol;
  // The honest number: one forward pass of the (bound-clipped) commands, no node states.
  Eigen::MatrixXd Uc = res.U.cwiseMax(model.vehicle().fmin).cwiseMin(model.vehicle().fmax);
  const FloorModel::Rollout fwd = model.simulate(x0, Uc);
  res.U = Uc;
  res.fwd_loss = -fwd.zmin_nodes;
  res.fwd_loss_sub = -std::min(0.0, fwd.zmin_sub);
  res.fwd_end_violation = model.endViolation(fwd.x_end);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

std::vector<Guess> selectGuesses(const FloorModel& model, const Eigen::VectorXd& x0, int starts,
                                 const std::vector<Guess>& extra) {
  std::vector<Guess> guesses = extra;
  const std::vector<Guess> fb = feedbackGuesses(model, x0);
  int taken = 0;
  for (const Guess& g : fb) {
    if (taken >= starts) break;
    bool dup = false;
    for (const Guess& h : guesses) dup = dup || (g.U - h.U).cwiseAbs().maxCoeff() < 1e-9;
    if (dup) continue;
    guesses.push_back(g);
    ++taken;
  }
  return guesses;
}

namespace {

/// The case's reported schedule is run r's (its forward re-simulation is the number).
void takeRun(const RunResult& r, const std::string& status, CaseResult* c) {
  c->ok = true;
  c->status = status;
  c->guess = r.guess;
  c->loss = r.fwd_loss;
  c->L = r.L;
  c->loss_sub = r.fwd_loss_sub;
  c->fwd_end_violation = r.fwd_end_violation;
  c->iterations = r.iterations;
  c->U = r.U;
}

/// One Ipopt run from guess g, counted in *feasible and reported with opt.verbose.
RunResult runFrom(const FloorModel& model, const Eigen::VectorXd& x0, const Guess& g,
                  const SolveOptions& opt, int* feasible) {
  RunResult r = solveFrom(model, x0, g, opt);
  *feasible += r.feasible;
  if (opt.verbose)
    std::printf("  -> %s, %d iterations, %.1f s: L %.4f m, violation %.1e, forward loss %.4f m "
                "(substeps %.4f), forward end violation %.1e\n",
                r.status_name.c_str(), r.iterations, r.seconds, r.L, r.violation, r.fwd_loss,
                r.fwd_loss_sub, r.fwd_end_violation);
  std::fflush(stdout);
  return r;
}

}  // namespace

CaseResult solveCase(const FloorModel& model, const Eigen::VectorXd& x0,
                     const std::vector<Guess>& guesses, const SolveOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  CaseResult c;
  for (const Guess& g : guesses) {
    if (opt.verbose)
      std::printf("  start %s: guess loss %.3f m, end violation %.2e\n", g.name.c_str(), g.loss,
                  g.violation);
    c.runs.push_back(runFrom(model, x0, g, opt, &c.feasible_runs));
  }
  // No start ended feasible: restart Ipopt from each run's final commands (nodes re-simulated,
  // so continuity is exact again, fresh L-BFGS memory and barrier), up to opt.retries rounds.
  for (int round = 0; round < opt.retries && c.feasible_runs == 0; ++round) {
    std::vector<RunResult> more;
    const std::size_t from = c.runs.size() - std::min(c.runs.size(), guesses.size());
    for (std::size_t i = from; i < c.runs.size(); ++i) {
      Guess g;
      g.name = c.runs[i].guess + "+restart";
      g.U = c.runs[i].U;
      const FloorModel::Rollout ro = model.simulate(x0, g.U);
      g.loss = -ro.zmin_nodes;
      g.violation = model.endViolation(ro.x_end);
      if (opt.verbose)
        std::printf("  restart %d from %s: loss %.3f m, end violation %.2e\n", round + 1,
                    c.runs[i].guess.c_str(), g.loss, g.violation);
      more.push_back(runFrom(model, x0, g, opt, &c.feasible_runs));
    }
    for (RunResult& r : more) c.runs.push_back(std::move(r));
  }
  const RunResult* best = nullptr;
  for (const RunResult& r : c.runs)
    if (r.feasible && (!best || r.L < best->L)) best = &r;
  if (best) {
    c.optimised = true;
    takeRun(*best, best->status_name, &c);
  } else {
    const Guess* gb = nullptr;
    for (const Guess& g : guesses)
      if (g.violation < opt.feas_tol && (!gb || g.loss < gb->loss)) gb = &g;
    // A run whose NLP point is not feasible but whose commands, flown forward, meet the end
    // constraints: an honest upper bound too (the forward pass is the number).
    const RunResult* fb = nullptr;
    for (const RunResult& r : c.runs)
      if (r.fwd_end_violation < opt.feas_tol && (!fb || r.fwd_loss < fb->fwd_loss)) fb = &r;
    if (fb && (!gb || fb->fwd_loss < gb->loss)) {
      takeRun(*fb, "forward_only(" + fb->status_name + ")", &c);
    } else if (gb) {
      c.ok = true;
      c.status = "guess_only";
      c.guess = gb->name + "[unoptimised]";
      const FloorModel::Rollout r = model.simulate(x0, gb->U);
      c.loss = -r.zmin_nodes;
      c.loss_sub = -std::min(0.0, r.zmin_sub);
      c.fwd_end_violation = model.endViolation(r.x_end);
      c.U = gb->U;
    } else {
      c.status = "NO_FEASIBLE_RUN";
      if (!c.runs.empty()) c.status += "(" + c.runs.front().status_name + ")";
      c.guess = "none";
    }
  }
  c.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

}  // namespace so3floor
