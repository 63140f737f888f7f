#pragma once
// Shared by the OcpQp tests: random convex OCP-QPs and two independent reference solutions
// built without any condensing or Riccati code (a direct KKT solve and a monolithic dense QP).

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "so3nmpc/qp/dense_qp.hpp"
#include "so3nmpc/qp/dense_qp_solver.hpp"
#include "so3nmpc/qp/ocp_qp.hpp"

namespace so3nmpc::qp::testing {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline Eigen::MatrixXd randn(int r, int c, std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0.0, scale);
  Eigen::MatrixXd m(r, c);
  for (int j = 0; j < c; ++j)
    for (int i = 0; i < r; ++i) m(i, j) = n(rng);
  return m;
}

inline OcpQpDims makeDims(int N, int nx, int nu, int ng_stage, int ng_terminal, int ng_initial = 0) {
  OcpQpDims d;
  d.N = N;
  d.nx = nx;
  d.nu = nu;
  d.ng.assign(N + 1, ng_stage);
  d.ng[0] = ng_initial;
  d.ng[N] = ng_terminal;
  return d;
}

/// Random convex problem: stage Hessians [Q S'; S R] = M'M + diag(0, I/2) so Q is only PSD
/// (rank-deficient) and R is PD; mildly unstable dynamics; rows and bounds left unbounded.
inline OcpQp randomOcpQp(const OcpQpDims& d, std::mt19937& rng) {
  OcpQp qp(d);
  const int nx = d.nx, nu = d.nu;
  for (int k = 0; k <= d.N; ++k) {
    const int rank = std::max(1, nx + nu - 3);
    const Eigen::MatrixXd M = randn(rank, nx + nu, rng, 0.7);
    Eigen::MatrixXd Hk = M.transpose() * M;
    Hk.bottomRightCorner(nu, nu) += 0.5 * Eigen::MatrixXd::Identity(nu, nu);
    qp.Q[k] = Hk.topLeftCorner(nx, nx);
    if (k < d.N) {
      qp.S[k] = Hk.bottomLeftCorner(nu, nx);
      qp.R[k] = Hk.bottomRightCorner(nu, nu);
      qp.r[k] = randn(nu, 1, rng);
      qp.A[k] = Eigen::MatrixXd::Identity(nx, nx) + randn(nx, nx, rng, 0.15);
      qp.B[k] = randn(nx, nu, rng, 0.5);
      qp.b[k] = randn(nx, 1, rng, 0.1);
      qp.D[k] = randn(d.ng[k], nu, rng);
    }
    qp.q[k] = randn(nx, 1, rng);
    qp.C[k] = randn(d.ng[k], nx, rng);
  }
  return qp;
}

/// Input bounds at +-u_max and soft (l1, l2) or hard two-sided rows |g| <= g_max on every row.
inline void addConstraints(OcpQp* qp, double u_max, double g_max, double l1, double l2) {
  const int N = qp->dims.N;
  for (int k = 0; k < N; ++k) {
    qp->lbu[k].setConstant(-u_max);
    qp->ubu[k].setConstant(u_max);
  }
  for (int k = 0; k <= N; ++k) {
    qp->lg[k].setConstant(-g_max);
    qp->ug[k].setConstant(g_max);
    qp->l1[k].setConstant(l1);
    qp->l2[k].setConstant(l2);
  }
}

/// Stacked primal of the reference solutions: [u_0, x_1, u_1, x_2, ..., u_{N-1}, x_N, s].
struct Layout {
  explicit Layout(const OcpQpDims& d) : dims(d), nz(d.N * (d.nu + d.nx)), ns(d.ngTotal()) {
    row0.assign(d.N + 2, 0);
    for (int k = 0; k <= d.N; ++k) row0[k + 1] = row0[k] + d.ng[k];
  }
  int u(int k) const { return k * (dims.nu + dims.nx); }              // k < N
  int x(int k) const { return (k - 1) * (dims.nu + dims.nx) + dims.nu; }  // k >= 1
  int s(int i) const { return nz + i; }
  OcpQpDims dims;
  int nz, ns;
  std::vector<int> row0;
};

/// Stage cost Hessian/gradient in the stacked variables [u, x] (x_0 enters as data).
inline void stackedCost(const OcpQp& qp, const Eigen::VectorXd& x0, const Layout& L,
                        Eigen::MatrixXd* H, Eigen::VectorXd* h) {
  const int N = qp.dims.N, nx = qp.dims.nx, nu = qp.dims.nu;
  for (int k = 0; k <= N; ++k) {
    if (k < N) {
      H->block(L.u(k), L.u(k), nu, nu) += qp.R[k];
      h->segment(L.u(k), nu) += qp.r[k];
    }
    if (k == 0) {
      h->segment(L.u(0), nu) += qp.S[0] * x0;
      continue;
    }
    H->block(L.x(k), L.x(k), nx, nx) += qp.Q[k];
    h->segment(L.x(k), nx) += qp.q[k];
    if (k < N) {
      H->block(L.u(k), L.x(k), nu, nx) += qp.S[k];
      H->block(L.x(k), L.u(k), nx, nu) += qp.S[k].transpose();
    }
  }
}

/// Reference 1: the equality-constrained QP (all inequalities ignored) by one dense KKT solve.
inline OcpQpSolution solveKktDirect(const OcpQp& qp, const Eigen::VectorXd& x0) {
  const OcpQpDims& d = qp.dims;
  const Layout L(d);
  const int N = d.N, nx = d.nx, nu = d.nu, n = L.nz, m = N * nx;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd h = Eigen::VectorXd::Zero(n);
  stackedCost(qp, x0, L, &H, &h);
  // x_{k+1} - A x_k - B u_k = b_k  (row block k).
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n);
  Eigen::VectorXd e = Eigen::VectorXd::Zero(m);
  for (int k = 0; k < N; ++k) {
    J.block(k * nx, L.x(k + 1), nx, nx).setIdentity();
    J.block(k * nx, L.u(k), nx, nu) = -qp.B[k];
    e.segment(k * nx, nx) = qp.b[k];
    if (k == 0) {
      e.segment(0, nx) += qp.A[0] * x0;
    } else {
      J.block(k * nx, L.x(k), nx, nx) = -qp.A[k];
    }
  }
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
  K.topLeftCorner(n, n) = H;
  K.topRightCorner(n, m) = J.transpose();
  K.bottomLeftCorner(m, n) = J;
  Eigen::VectorXd rhs(n + m);
  rhs << -h, e;
  const Eigen::VectorXd sol = K.fullPivLu().solve(rhs);
  OcpQpSolution out(d);
  out.x[0] = x0;
  for (int k = 0; k < N; ++k) {
    out.u[k] = sol.segment(L.u(k), nu);
    out.x[k + 1] = sol.segment(L.x(k + 1), nx);
    // K z = rhs with +J' nu: nu_k multiplies (x_{k+1} - A x_k - B u_k - b_k) = -(our pi_k).
    out.pi[k] = -sol.segment(n + k * nx, nx);
  }
  out.status = QpStatus::kSolved;
  return out;
}

/// Reference 2: the monolithic (uncondensed) QP, states as variables, dynamics as equality
/// rows, one slack per general row, solved by DenseQpSolver.
struct Monolithic {
  Monolithic(const OcpQp& qp, const Eigen::VectorXd& x0)
      : L(qp.dims), dense(L.nz + L.ns, qp.dims.N * qp.dims.nx + 2 * L.ns),
        solver(L.nz + L.ns, qp.dims.N * qp.dims.nx + 2 * L.ns), sol(qp.dims) {
    const OcpQpDims& d = qp.dims;
    const int N = d.N, nx = d.nx, nu = d.nu, ns = L.ns, nd = N * nx;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(L.nz, L.nz);
    Eigen::VectorXd h = Eigen::VectorXd::Zero(L.nz);
    stackedCost(qp, x0, L, &H, &h);
    dense.H.topLeftCorner(L.nz, L.nz) = H;
    dense.g.head(L.nz) = h;
    for (int k = 0; k < N; ++k) {
      dense.lb.segment(L.u(k), nu) = qp.lbu[k];
      dense.ub.segment(L.u(k), nu) = qp.ubu[k];
      dense.A.block(k * nx, L.x(k + 1), nx, nx).setIdentity();
      dense.A.block(k * nx, L.u(k), nx, nu) = -qp.B[k];
      Eigen::VectorXd e = qp.b[k];
      if (k == 0) {
        e += qp.A[0] * x0;
      } else {
        dense.A.block(k * nx, L.x(k), nx, nx) = -qp.A[k];
      }
      dense.lbA.segment(k * nx, nx) = e;
      dense.ubA.segment(k * nx, nx) = e;
    }
    for (int k = 0; k <= N; ++k) {
      for (int j = 0; j < d.ng[k]; ++j) {
        const int i = L.row0[k] + j, lo = nd + i, up = nd + ns + i;
        const bool soft = qp.l1[k](j) > 0.0;
        double shift = 0.0;  // x_0 is data, not a variable
        if (k == 0) {
          shift = qp.C[0].row(j).dot(x0);
        } else {
          dense.A.row(lo).segment(L.x(k), nx) = qp.C[k].row(j);
        }
        if (k < N) dense.A.row(lo).segment(L.u(k), nu) = qp.D[k].row(j);
        dense.lb(L.s(i)) = 0.0;
        dense.ub(L.s(i)) = soft ? kInf : 0.0;
        dense.H(L.s(i), L.s(i)) = soft ? qp.l2[k](j) : 1.0;
        dense.g(L.s(i)) = soft ? qp.l1[k](j) : 0.0;
        dense.A.row(up) = dense.A.row(lo);
        dense.A(lo, L.s(i)) = 1.0;
        dense.A(up, L.s(i)) = -1.0;
        dense.lbA(lo) = qp.lg[k](j) - shift;
        dense.ubA(up) = qp.ug[k](j) - shift;
      }
    }
    status = solver.solve(dense);
    const Eigen::VectorXd& z = solver.x();
    sol.x[0] = x0;
    for (int k = 0; k < N; ++k) {
      sol.u[k] = z.segment(L.u(k), nu);
      sol.x[k + 1] = z.segment(L.x(k + 1), nx);
    }
    for (int k = 0; k <= N; ++k) {
      for (int j = 0; j < d.ng[k]; ++j) sol.slack[k](j) = z(L.s(L.row0[k] + j));
    }
  }
  Layout L;
  DenseQp dense;
  DenseQpSolver solver;
  OcpQpSolution sol;
  QpStatus status;
};

inline double maxDiff(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].size() > 0) m = std::max(m, (a[i] - b[i]).lpNorm<Eigen::Infinity>());
  }
  return m;
}

}  // namespace so3nmpc::qp::testing

namespace so3nmpc::qp::testing {

/// NMPC-shaped problem: nx = 12 attitude state [b1 b2 b3 omega], nu = 6 rotor thrusts in
/// [0, 8] N around hover 2.5 N, 3 soft rate rows |omega| <= omega_max at k = 1..N and one soft
/// terminal row on omega_z. The linearisation is random but physically scaled (dt = 10 ms).
inline OcpQp nmpcLikeQp(int N, std::mt19937& rng, double omega_max = 2.0) {
  const int nx = 12, nu = 6;
  OcpQpDims d;
  d.N = N;
  d.nx = nx;
  d.nu = nu;
  d.ng.assign(N + 1, 3);
  d.ng[0] = 0;
  d.ng[N] = 4;
  OcpQp qp(d);
  const double dt = 0.01;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(nx, nx);
  Q.topLeftCorner(9, 9).diagonal().setConstant(20.0);
  Q.bottomRightCorner(3, 3).diagonal().setConstant(1.0);
  // The attitude error only sees two directions of each column: Q stays rank-deficient.
  Q.block(0, 0, 3, 3)(2, 2) = 0.0;
  for (int k = 0; k <= N; ++k) {
    qp.Q[k] = (k == N ? 10.0 : 1.0) * Q;
    qp.q[k] = randn(nx, 1, rng, 0.5);
    if (k < N) {
      qp.A[k] = Eigen::MatrixXd::Identity(nx, nx) + randn(nx, nx, rng, 0.3 * dt);
      qp.A[k].block(0, 9, 9, 3) += randn(9, 3, rng, dt);
      qp.B[k] = Eigen::MatrixXd::Zero(nx, nu);
      qp.B[k].bottomRows(3) = randn(3, nu, rng, 6.0 * dt);
      qp.B[k].topRows(9) = randn(9, nu, rng, 0.2 * dt * dt);
      qp.b[k] = randn(nx, 1, rng, 0.01);
      qp.R[k] = 0.1 * Eigen::MatrixXd::Identity(nu, nu);
      qp.r[k] = randn(nu, 1, rng, 0.2);
      qp.lbu[k].setConstant(-2.5);  // inputs are deviations from hover thrust 2.5 N
      qp.ubu[k].setConstant(5.5);
    }
    if (k >= 1) {
      qp.C[k].topRows(3).rightCols(3).setIdentity();
      qp.lg[k].head(3).setConstant(-omega_max);
      qp.ug[k].head(3).setConstant(omega_max);
      qp.l1[k].head(3).setConstant(100.0);
      qp.l2[k].head(3).setConstant(1000.0);
    }
  }
  qp.C[N](3, 11) = 1.0;  // terminal yaw-rate row
  qp.lg[N](3) = -0.5;
  qp.ug[N](3) = 0.5;
  qp.l1[N](3) = 50.0;
  qp.l2[N](3) = 100.0;
  return qp;
}

/// An NMPC-like initial state: unit attitude columns perturbed, body rates of a few rad/s.
inline Eigen::VectorXd nmpcLikeX0(std::mt19937& rng) {
  Eigen::VectorXd x0 = randn(12, 1, rng, 0.3);
  x0.segment(0, 3) += Eigen::Vector3d::UnitX();
  x0.segment(3, 3) += Eigen::Vector3d::UnitY();
  x0.segment(6, 3) += Eigen::Vector3d::UnitZ();
  x0.tail(3) = randn(3, 1, rng, 2.5);
  return x0;
}

}  // namespace so3nmpc::qp::testing
