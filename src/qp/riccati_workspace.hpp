#pragma once
// Private to RiccatiSolver: per-stage buffers of the interior-point method and the Newton-system
// routines that work on them. Everything is sized in the constructor.
//
// Inequalities of stage k are stored in one vector of length m = 2 nu + 4 ng with segments
//   [lb | ub | L | U | SL | SU]
// lb/ub: u - lbu >= 0, ubu - u >= 0; L/U: g - lg + sl >= 0, ug - g + su >= 0 (g = C x + D u,
// sl/su only on soft rows); SL/SU: sl >= 0, su >= 0, whose "slack" t is the variable sl/su itself.
// Absent inequalities (infinite bound, or SL/SU of a hard row) have mask 0, t = 1, lambda = 0.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "so3nmpc/qp/ocp_qp.hpp"

namespace so3nmpc::qp::detail {

/// Buffers of one stage (k = N has nu = 0: no input, no dynamics).
struct RiccatiStage {
  RiccatiStage(int nx, int nu, int ng);

  int nu, ng, m;
  int oUb() const { return nu; }
  int oL() const { return 2 * nu; }
  int oU() const { return 2 * nu + ng; }
  int oSl() const { return 2 * nu + 2 * ng; }
  int oSu() const { return 2 * nu + 3 * ng; }

  // Iterate.
  Eigen::VectorXd u, x, pi;     ///< pi: multiplier of x_{k+1} = A x + B u + b (k < N)
  Eigen::VectorXd t, lam, mask;
  Eigen::VectorXd soft;         ///< 1 for soft rows
  // Residuals.
  Eigen::VectorXd g;            ///< row values C x + D u
  Eigen::VectorXd lam_row;      ///< net row multiplier lam_L - lam_U
  Eigen::VectorXd rd_u, rd_x;   ///< Lagrangian gradient in u and x
  Eigen::VectorXd rd_sl, rd_su; ///< Lagrangian gradient in the slack variables
  Eigen::VectorXd rp;           ///< c(y) - t (zero on the SL/SU segments)
  Eigen::VectorXd rdyn;         ///< A x + B u + b - x_{k+1}
  // Newton system.
  Eigen::VectorXd sigma, rc, w;
  Eigen::VectorXd dL, dU, rhoL, rhoU, omega, what;
  Eigen::MatrixXd Rt, St, Qt, WC, WD;
  Eigen::VectorXd rhat, qhat;
  Eigen::MatrixXd P, K, BtP, Se, Re, AK, PAK, RK;
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd p, kk, v, re;
  // Step.
  Eigen::VectorXd du, dx, dpi, dt, dlam, dt_aff, dlam_aff, av;
};

/// Newton-system machinery over all stages for one OcpQp.
struct RiccatiNewton {
  explicit RiccatiNewton(const OcpQpDims& dims);

  /// Norms of the current iterate's residuals.
  struct Measures {
    double stationarity = 0.0;  ///< Lagrangian gradient
    double feasibility = 0.0;   ///< dynamics and c(y) - t
    double mu = 0.0;            ///< average t_i lam_i (centring)
    double max_comp = 0.0;      ///< largest t_i lam_i (termination)
    double max_lam = 0.0;       ///< largest multiplier (divergence: infeasible hard rows)
    int n_active = 0;           ///< number of inequalities present
    bool finite = true;         ///< every residual is finite (NaN would hide in max())
  };
  /// Row values and all residuals of the current iterate.
  Measures evaluate(const OcpQp& qp);
  /// Stage Hessians with barrier terms and the Riccati factorisation. False if some
  /// R_k + B'P B is not positive definite.
  bool factorize(const OcpQp& qp);
  /// With stages' rc set (complementarity residual t.lam - target), the Newton direction.
  void solve(const OcpQp& qp);
  /// Largest alpha > 0 keeping t and lam non-negative along the current direction (+inf when
  /// no entry decreases).
  double maxStep() const;

  OcpQpDims dims;
  std::vector<RiccatiStage> stages;
};

}  // namespace so3nmpc::qp::detail
