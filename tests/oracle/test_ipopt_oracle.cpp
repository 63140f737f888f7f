// The NMPC's run-to-convergence solution against an independent NLP solve of the same
// discretised OCP by Ipopt (interior point, limited-memory BFGS Hessian, no Gauss-Newton):
// same Crouch-Grossman shooting map, same least-squares cost, the soft constraints with explicit
// slack variables (l1 s + 1/2 l2 s^2, s >= 0), the same initial guess (the hover simulation).
// Tolerances: thrusts to 1e-4 N, states to 1e-5, objective to 1e-7 relative. The KKT residuals
// of the NMPC's solution are computed from the NLP's gradients and the QP multipliers.
#include <gtest/gtest.h>

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "so3nmpc/nmpc/rti_solver.hpp"

using namespace so3nmpc;
using Ipopt::Index;
using Ipopt::Number;

namespace {

constexpr double kIpoptInf = 2e19;

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

/// One soft constraint side: g_row(x_k) + sign * s >= or <= bound.
struct SoftSide {
  int node, row, slack;
  bool lower;  ///< g + s >= bound (else g - s <= bound)
  double bound;
};

/// The discretised OCP as an Ipopt TNLP. Variables [x_0, u_0, ..., x_{N-1}, u_{N-1}, x_N, s].
class OcpNlp final : public Ipopt::TNLP {
 public:
  OcpNlp(const ocp::AttitudeOcp& ocp, const std::vector<ocp::NodeParams>& params, const Vec12& x0,
         const std::vector<Vec12>& xs_guess, const std::vector<RotorVec>& us_guess)
      : ocp_(ocp), params_(params), x0_(x0), xg_(xs_guess), ug_(us_guess) {
    N_ = ocp.N();
    nu_ = ocp.nu();
    for (int k = 0; k <= N_; ++k) {
      ocp::ConstraintBounds b;
      ocp.constraintBounds(k, params_[static_cast<std::size_t>(k)], &b);
      for (int i = 0; i < ocp.constraintCount(k); ++i) {
        const int s = static_cast<int>(slack_l1_.size());
        slack_l1_.push_back(b.l1(i));
        slack_l2_.push_back(b.l2(i));
        slack_node_.push_back(k);
        slack_row_.push_back(i);
        if (std::isfinite(b.lower(i))) sides_.push_back({k, i, s, true, b.lower(i)});
        if (std::isfinite(b.upper(i))) sides_.push_back({k, i, s, false, b.upper(i)});
      }
    }
  }

  int xIndex(int k) const { return k * (12 + nu_); }
  int uIndex(int k) const { return k * (12 + nu_) + 12; }
  int sIndex(int s) const { return N_ * (12 + nu_) + 12 + s; }
  int numVars() const { return sIndex(static_cast<int>(slack_l1_.size())); }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& style) override {
    n = numVars();
    m = 12 * N_ + static_cast<Index>(sides_.size());
    nnz_jac_g = N_ * (12 * 12 + 12 * nu_ + 12) + 2 * static_cast<Index>(sides_.size());
    nnz_h_lag = 0;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = -kIpoptInf;
      x_u[i] = kIpoptInf;
    }
    for (int i = 0; i < 12; ++i) x_l[i] = x_u[i] = x0_(i);  // x_0 fixed
    for (int k = 0; k < N_; ++k) {
      const ocp::NodeParams& p = params_[static_cast<std::size_t>(k)];
      for (int j = 0; j < nu_; ++j) {
        x_l[uIndex(k) + j] = p.f_min(j);
        x_u[uIndex(k) + j] = p.f_max(j);
      }
    }
    for (std::size_t s = 0; s < slack_l1_.size(); ++s) x_l[sIndex(static_cast<int>(s))] = 0.0;
    for (Index r = 0; r < 12 * N_; ++r) g_l[r] = g_u[r] = 0.0;
    for (std::size_t i = 0; i < sides_.size(); ++i) {
      const Index r = 12 * N_ + static_cast<Index>(i);
      g_l[r] = sides_[i].lower ? sides_[i].bound : -kIpoptInf;
      g_u[r] = sides_[i].lower ? kIpoptInf : sides_[i].bound;
    }
    (void)m;
    return true;
  }

  bool get_starting_point(Index, bool, Number* z, bool, Number*, Number*, Index, bool,
                          Number*) override {
    for (int k = 0; k <= N_; ++k) {
      for (int i = 0; i < 12; ++i) z[xIndex(k) + i] = xg_[static_cast<std::size_t>(k)](i);
      if (k < N_) {
        for (int j = 0; j < nu_; ++j) z[uIndex(k) + j] = ug_[static_cast<std::size_t>(k)](j);
      }
    }
    // Slacks at the initial guess's violation (the smallest feasible value).
    for (std::size_t s = 0; s < slack_l1_.size(); ++s) z[sIndex(static_cast<int>(s))] = 0.0;
    for (const SoftSide& side : sides_) {
      const double g = rowValue(z, side.node, side.row);
      const double viol = side.lower ? side.bound - g : g - side.bound;
      double& sv = z[sIndex(side.slack)];
      sv = std::max(sv, viol);
    }
    return true;
  }

  bool eval_f(Index, const Number* z, bool, Number& f) override {
    f = 0.0;
    for (int k = 0; k < N_; ++k)
      f += ocp_.stageCost(params_[static_cast<std::size_t>(k)], x(z, k), u(z, k));
    f += ocp_.terminalCost(params_.back(), x(z, N_));
    for (std::size_t s = 0; s < slack_l1_.size(); ++s) {
      const double v = z[sIndex(static_cast<int>(s))];
      f += slack_l1_[s] * v + 0.5 * slack_l2_[s] * v * v;
    }
    return true;
  }

  bool eval_grad_f(Index n, const Number* z, bool, Number* grad) override {
    std::fill(grad, grad + n, 0.0);
    for (int k = 0; k < N_; ++k) {
      ocp::StageResidual r;
      ocp::StageJx Jx;
      ocp::StageJu Ju;
      ocp_.stageResidual(params_[static_cast<std::size_t>(k)], x(z, k), u(z, k), &r, &Jx, &Ju);
      const Vec12 gx = 2.0 * Jx.transpose() * r;
      const Eigen::VectorXd gu = 2.0 * Ju.transpose() * r;
      for (int i = 0; i < 12; ++i) grad[xIndex(k) + i] += gx(i);
      for (int j = 0; j < nu_; ++j) grad[uIndex(k) + j] += gu(j);
    }
    ocp::TerminalResidual rN;
    ocp::TerminalJx JN;
    ocp_.terminalResidual(params_.back(), x(z, N_), &rN, &JN);
    const Vec12 gN = 2.0 * JN.transpose() * rN;
    for (int i = 0; i < 12; ++i) grad[xIndex(N_) + i] += gN(i);
    for (std::size_t s = 0; s < slack_l1_.size(); ++s) {
      grad[sIndex(static_cast<int>(s))] =
          slack_l1_[s] + slack_l2_[s] * z[sIndex(static_cast<int>(s))];
    }
    return true;
  }

  bool eval_g(Index, const Number* z, bool, Index, Number* g) override {
    for (int k = 0; k < N_; ++k) {
      Vec12 xn;
      ocp_.dynamics(x(z, k), u(z, k), &xn);
      const Vec12 d = x(z, k + 1) - xn;
      for (int i = 0; i < 12; ++i) g[12 * k + i] = d(i);
    }
    for (std::size_t i = 0; i < sides_.size(); ++i) {
      const SoftSide& sd = sides_[i];
      const double s = z[sIndex(sd.slack)];
      g[12 * N_ + static_cast<Index>(i)] = rowValue(z, sd.node, sd.row) + (sd.lower ? s : -s);
    }
    return true;
  }

  bool eval_jac_g(Index, const Number* z, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    Index e = 0;
    for (int k = 0; k < N_; ++k) {
      Mat12 A;
      Mat12xU B;
      Vec12 xn;
      if (values) ocp_.dynamics(x(z, k), u(z, k), &xn, &A, &B);
      for (int i = 0; i < 12; ++i) {
        for (int j = 0; j < 12; ++j, ++e) {
          if (values) {
            values[e] = -A(i, j);
          } else {
            iRow[e] = 12 * k + i;
            jCol[e] = xIndex(k) + j;
          }
        }
        for (int j = 0; j < nu_; ++j, ++e) {
          if (values) {
            values[e] = -B(i, j);
          } else {
            iRow[e] = 12 * k + i;
            jCol[e] = uIndex(k) + j;
          }
        }
        if (values) {
          values[e] = 1.0;
        } else {
          iRow[e] = 12 * k + i;
          jCol[e] = xIndex(k + 1) + i;
        }
        ++e;
      }
    }
    for (std::size_t i = 0; i < sides_.size(); ++i) {
      const SoftSide& sd = sides_[i];
      const Index r = 12 * N_ + static_cast<Index>(i);
      ocp::ConstraintVec g;
      ocp::ConstraintJx G;
      ocp_.constraints(sd.node, values ? x(z, sd.node) : xg_[static_cast<std::size_t>(sd.node)], &g,
                       &G);
      int col = 0;
      G.row(sd.row).cwiseAbs().maxCoeff(&col);  // every row reads one embedding entry
      if (values) {
        values[e] = G(sd.row, col);
        values[e + 1] = sd.lower ? 1.0 : -1.0;
      } else {
        iRow[e] = iRow[e + 1] = r;
        jCol[e] = xIndex(sd.node) + col;
        jCol[e + 1] = sIndex(sd.slack);
      }
      e += 2;
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* z, const Number*,
                         const Number*, Index, const Number*, const Number*, Number obj,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    status_ = status;
    objective_ = obj;
    solution_.assign(z, z + n);
  }

  Vec12 x(const Number* z, int k) const { return Eigen::Map<const Vec12>(z + xIndex(k)); }
  RotorVec u(const Number* z, int k) const {
    return Eigen::Map<const Eigen::VectorXd>(z + uIndex(k), nu_);
  }
  double rowValue(const Number* z, int node, int row) const {
    ocp::ConstraintVec g;
    ocp_.constraints(node, x(z, node), &g);
    return g(row);
  }

  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  double objective_ = 0.0;
  std::vector<double> solution_;

 private:
  const ocp::AttitudeOcp& ocp_;
  std::vector<ocp::NodeParams> params_;
  Vec12 x0_;
  std::vector<Vec12> xg_;
  std::vector<RotorVec> ug_;
  int N_ = 0, nu_ = 0;
  std::vector<double> slack_l1_, slack_l2_;
  std::vector<int> slack_node_, slack_row_;
  std::vector<SoftSide> sides_;
};

/// Infinity-norm KKT residuals of the NLP at the solver's iterate, with the multipliers of its
/// last QP (Lagrangian f + sum pi'(Phi(x,u) - x+) - lam_u'u - lam_g'g(x), as in ocp_qp.hpp).
struct Kkt {
  double stationarity = 0.0, dynamics = 0.0, bounds = 0.0, complementarity = 0.0;
};

Kkt kktOf(const nmpc::RtiSolver& s) {
  const ocp::AttitudeOcp& o = s.ocp();
  const qp::OcpQpSolution& sol = s.qpSolution();
  const int N = s.N();
  Kkt r;
  std::vector<Vec12> gx(static_cast<std::size_t>(N + 1));
  for (int k = 0; k <= N; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const Vec12& x = s.states()[kk];
    if (k < N) {
      ocp::StageResidual res;
      ocp::StageJx Jx;
      ocp::StageJu Ju;
      o.stageResidual(s.nodeParams(k), x, s.controls()[kk], &res, &Jx, &Ju);
      Vec12 xn;
      Mat12 A;
      Mat12xU B;
      o.dynamics(x, s.controls()[kk], &xn, &A, &B);
      r.dynamics = std::max(r.dynamics, (s.states()[kk + 1] - xn).cwiseAbs().maxCoeff());
      const Eigen::VectorXd gu =
          2.0 * Ju.transpose() * res + B.transpose() * sol.pi[kk] - sol.lam_u[kk];
      r.stationarity = std::max(r.stationarity, gu.cwiseAbs().maxCoeff());
      gx[kk] = 2.0 * Jx.transpose() * res + A.transpose() * sol.pi[kk];
      for (int j = 0; j < o.nu(); ++j) {
        const double uj = s.controls()[kk](j);
        const ocp::NodeParams& p = s.nodeParams(k);
        r.bounds = std::max({r.bounds, p.f_min(j) - uj, uj - p.f_max(j)});
        const double lam = sol.lam_u[kk](j);
        const double dist = lam > 0 ? uj - p.f_min(j) : p.f_max(j) - uj;
        r.complementarity = std::max(r.complementarity, std::abs(lam) * dist);
      }
    } else {
      ocp::TerminalResidual res;
      ocp::TerminalJx Jx;
      o.terminalResidual(s.nodeParams(k), x, &res, &Jx);
      gx[kk] = 2.0 * Jx.transpose() * res;
    }
    if (o.constraintCount(k) > 0) {
      ocp::ConstraintVec g;
      ocp::ConstraintJx G;
      o.constraints(k, x, &g, &G);
      gx[kk] -= G.transpose() * sol.lam_g[kk];
    }
    if (k >= 1) {
      const Vec12 st = gx[kk] - sol.pi[kk - 1];
      r.stationarity = std::max(r.stationarity, st.cwiseAbs().maxCoeff());
    }
  }
  return r;
}

struct Case {
  const char* name;
  Vec3 rotvec;
  Vec3 omega;
  Vec3 yaw_target;  ///< R_d = exp(yaw_target^)
  Vec3 omega_d;
};

class IpoptOracle : public ::testing::TestWithParam<Case> {};

TEST_P(IpoptOracle, RunToConvergenceMatchesIpopt) {
  const Case c = GetParam();
  ocp::AttitudeOcp o(firefly(), ocp::OcpSettings{});
  nmpc::RtiSettings rs;
  rs.run_to_convergence = true;
  rs.step_tolerance = 1e-11;
  rs.max_iterations = 200;
  nmpc::RtiSolver s(o, rs);
  ocp::NodeParams p = o.hoverParams(firefly().mass() * kGravity);
  p.R_d = so3::exp(c.yaw_target);
  p.omega_d = c.omega_d;
  std::vector<ocp::NodeParams> params(static_cast<std::size_t>(o.N() + 1), p);
  for (int k = 0; k <= o.N(); ++k) ASSERT_TRUE(s.setNodeParams(k, p));
  const Vec12 x0 = packAttitude(so3::exp(c.rotvec), c.omega);
  ASSERT_TRUE(s.initialize(x0));
  const std::vector<Vec12> xs_guess = s.states();
  const std::vector<RotorVec> us_guess = s.controls();

  // One real-time iteration first: how far a single Gauss-Newton step gets.
  nmpc::RtiSettings one;
  nmpc::RtiSolver rti(o, one);
  for (int k = 0; k <= o.N(); ++k) rti.setNodeParams(k, p);
  rti.initialize(x0);
  rti.prepare();
  RotorVec u_rti;
  rti.feedback(x0, &u_rti);
  const Kkt k_rti = kktOf(rti);

  ASSERT_TRUE(s.prepare());
  RotorVec u0;
  const nmpc::RtiResult& r = s.feedback(x0, &u0);
  ASSERT_LT(r.step_norm, 1e-9) << "NMPC did not converge: " << toString(r.status);
  const Kkt k_conv = kktOf(s);

  Ipopt::SmartPtr<OcpNlp> nlp = new OcpNlp(o, params, x0, xs_guess, us_guess);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetIntegerValue("limited_memory_max_history", 50);
  app->Options()->SetNumericValue("tol", 1e-12);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-12);
  app->Options()->SetNumericValue("acceptable_tol", 1e-10);
  app->Options()->SetIntegerValue("max_iter", 5000);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  ASSERT_EQ(app->Initialize(), Ipopt::Solve_Succeeded);
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::GetRawPtr(nlp));
  ASSERT_TRUE(st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level)
      << "Ipopt status " << st;
  Number dual_inf, constr_viol, compl_inf, kkt_err;
  app->Statistics()->Infeasibilities(dual_inf, constr_viol, compl_inf, kkt_err);

  double du = 0.0, dx = 0.0;
  for (int k = 0; k < o.N(); ++k) {
    du = std::max(du, (nlp->u(nlp->solution_.data(), k) - s.controls()[k]).cwiseAbs().maxCoeff());
  }
  for (int k = 0; k <= o.N(); ++k) {
    dx = std::max(dx, (nlp->x(nlp->solution_.data(), k) - s.states()[k]).cwiseAbs().maxCoeff());
  }
  const double obj_nmpc = s.objective();
  const double rel_obj = std::abs(obj_nmpc - nlp->objective_) / std::max(1.0, std::abs(obj_nmpc));
  std::printf(
      "[oracle %s] Gauss-Newton iterations %d (max slack %.3g), max|du| %.2e N, max|dx| %.2e, "
      "objective NMPC "
      "%.10g Ipopt %.10g (rel %.1e), Ipopt iterations %d (dual inf %.1e, constr viol %.1e, "
      "compl %.1e)\n",
      c.name, r.sqp_iterations, r.max_slack, du, dx, obj_nmpc, nlp->objective_, rel_obj,
      app->Statistics()->IterationCount(), dual_inf, constr_viol, compl_inf);
  std::printf(
      "[oracle %s] KKT of the converged NMPC: stationarity %.1e, dynamics %.1e, bounds %.1e, "
      "complementarity %.1e; after ONE real-time iteration: stationarity %.1e, dynamics %.1e, "
      "max|u0 - u0*| %.2e N\n",
      c.name, k_conv.stationarity, k_conv.dynamics, k_conv.bounds, k_conv.complementarity,
      k_rti.stationarity, k_rti.dynamics, (u_rti - u0).cwiseAbs().maxCoeff());

  EXPECT_LT(du, 1e-4);
  EXPECT_LT(dx, 1e-5);
  EXPECT_LT(rel_obj, 1e-7);
  // Scaled to the gradient of the cost (|grad| ~ 1e3..1e5 with these weights).
  EXPECT_LT(k_conv.stationarity, 1e-5);
  EXPECT_LT(k_conv.dynamics, 1e-10);
  EXPECT_LE(k_conv.bounds, 1e-9);
  EXPECT_LT(k_conv.complementarity, 1e-6);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, IpoptOracle,
    ::testing::Values(
        // Moderate error with spin and a turning target: constraints inactive.
        Case{"moderate", Vec3(0.5, -0.3, 0.2), Vec3(1.0, -2.0, 0.5), Vec3(0, 0, 0.3),
             Vec3(0, 0, 0.5)},
        // 90 degrees: the terminal cone is relaxed and rotors saturate.
        Case{"tilt90", Vec3(M_PI / 2, 0.0, 0.0), Vec3::Zero(), Vec3::Zero(), Vec3::Zero()},
        // Spinning above the 17.45 rad/s rate limit: the soft rate rows are relaxed.
        Case{"fast_spin", Vec3(0.2, 0.1, 0.0), Vec3(18.5, 0.0, 3.0), Vec3::Zero(), Vec3::Zero()}),
    [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

}  // namespace
