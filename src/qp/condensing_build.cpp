// The x0-independent part of condensing: O(N^2) block recursions, no dense inverses.
#include <algorithm>
#include <limits>
#include <utility>

#include "condensing_workspace.hpp"

namespace so3nmpc::qp::detail {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

Condenser::Condenser(const OcpQpDims& d) : dims(d), nU(d.N * d.nu), ns(d.ngTotal()) {
  const int N = d.N, nx = d.nx, nu = d.nu;
  row0.resize(N + 2);
  row0[0] = 0;
  for (int k = 0; k <= N; ++k) row0[k + 1] = row0[k] + d.ng[k];
  Gamma.setZero(N * nx, nU);
  Phi.setZero(N * nx, nx);
  c.setZero(N * nx);
  W.setZero(nx, nu);
  Wn.setZero(nx, nu);
  P.setZero(nx, nx);
  Pn.setZero(nx, nx);
  p.setZero(nx);
  pn.setZero(nx);
  Gx.setZero(nU, nx);
  g0.setZero(nU);
  Cx.setZero(ns, nx);
  cg.setZero(ns);
  shift.setZero(ns);
  soft.setZero(ns);
}

void Condenser::build(const OcpQp& qp, DenseQp* dense) {
  const int N = dims.N, nx = dims.nx, nu = dims.nu;
  auto gam = [&](int k, int j) { return Gamma.block((k - 1) * nx, j * nu, nx, nu); };  // k >= 1
  auto phi = [&](int k) { return Phi.block((k - 1) * nx, 0, nx, nx); };
  auto cst = [&](int k) { return c.segment((k - 1) * nx, nx); };

  // State sensitivities: one GEMM per stage on the whole block row.
  Phi.topRows(nx) = qp.A[0];
  Gamma.block(0, 0, nx, nu) = qp.B[0];
  c.head(nx) = qp.b[0];
  for (int k = 1; k < N; ++k) {
    Phi.middleRows(k * nx, nx).noalias() = qp.A[k] * Phi.middleRows((k - 1) * nx, nx);
    Gamma.block(k * nx, 0, nx, k * nu).noalias() =
        qp.A[k] * Gamma.block((k - 1) * nx, 0, nx, k * nu);
    Gamma.block(k * nx, k * nu, nx, nu) = qp.B[k];
    c.segment(k * nx, nx) = qp.b[k];
    c.segment(k * nx, nx).noalias() += qp.A[k] * c.segment((k - 1) * nx, nx);
  }

  // Hessian, column block j: W_{i,j} = sum_{k>i} (A_{k-1}..A_{i+1})' Q_k Gamma_{k,j}, swept
  // backwards; H_ij = S_i Gamma_ij + B_i' W_ij (i > j), H_jj = R_j + B_j' W_jj.
  Eigen::MatrixXd& H = dense->H;
  for (int j = 0; j < N; ++j) {
    W.noalias() = qp.Q[N] * gam(N, j);
    for (int i = N - 1; i > j; --i) {
      auto Hij = H.block(i * nu, j * nu, nu, nu);
      Hij.noalias() = qp.S[i] * gam(i, j);
      Hij.noalias() += qp.B[i].transpose() * W;
      H.block(j * nu, i * nu, nu, nu) = Hij.transpose();
      Wn.noalias() = qp.Q[i] * gam(i, j);
      Wn.noalias() += qp.A[i].transpose() * W;
      std::swap(W, Wn);
    }
    auto Hjj = H.block(j * nu, j * nu, nu, nu);
    Hjj = qp.R[j];
    Hjj.noalias() += qp.B[j].transpose() * W;
    for (int a = 0; a < nu; ++a) {  // exact symmetry for the dense solver's check
      for (int b = a + 1; b < nu; ++b) {
        const double s = 0.5 * (Hjj(a, b) + Hjj(b, a));
        Hjj(a, b) = s;
        Hjj(b, a) = s;
      }
    }
  }

  // Gradient g0 + Gx x0 by the adjoint sweep  P_i = Q_i Phi_i + A_i' P_{i+1}, same for p.
  P.noalias() = qp.Q[N] * phi(N);
  p = qp.q[N];
  p.noalias() += qp.Q[N] * cst(N);
  for (int i = N - 1; i >= 0; --i) {
    auto Gi = Gx.middleRows(i * nu, nu);
    auto gi = g0.segment(i * nu, nu);
    Gi.noalias() = qp.B[i].transpose() * P;
    gi = qp.r[i];
    gi.noalias() += qp.B[i].transpose() * p;
    if (i == 0) {
      Gi += qp.S[0];  // Phi_0 = I, c_0 = 0
      break;
    }
    Gi.noalias() += qp.S[i] * phi(i);
    gi.noalias() += qp.S[i] * cst(i);
    Pn.noalias() = qp.Q[i] * phi(i);
    Pn.noalias() += qp.A[i].transpose() * P;
    pn = qp.q[i];
    pn.noalias() += qp.Q[i] * cst(i);
    pn.noalias() += qp.A[i].transpose() * p;
    std::swap(P, Pn);
    std::swap(p, pn);
  }

  // Slack block of the Hessian and gradient, and all variable bounds.
  const int nv = nU + ns;
  for (int k = 0; k < N; ++k) {
    dense->lb.segment(k * nu, nu) = qp.lbu[k];
    dense->ub.segment(k * nu, nu) = qp.ubu[k];
  }
  for (int k = 0; k <= N; ++k) {
    for (int j = 0; j < dims.ng[k]; ++j) {
      const int i = row0[k] + j;
      const bool is_soft = isSoftRow(qp.l1[k](j));
      soft(i) = is_soft ? 1 : 0;
      // A hard row's slack is fixed to 0; its unit curvature keeps H positive definite.
      dense->H(nU + i, nU + i) = is_soft ? qp.l2[k](j) : 1.0;
      dense->g(nU + i) = is_soft ? qp.l1[k](j) : 0.0;
      dense->lb(nU + i) = 0.0;
      dense->ub(nU + i) = is_soft ? kInf : 0.0;
    }
  }

  // Condensed rows G = C_k Gamma_k + D_k E_k, the x0 map Cx = C_k Phi_k and cg = C_k c_k.
  Eigen::MatrixXd& A = dense->A;
  for (int k = 0; k <= N; ++k) {
    const int m = dims.ng[k], o = row0[k];
    if (m == 0) continue;
    auto G = A.block(o, 0, m, nU);
    if (k == 0) {
      Cx.middleRows(o, m) = qp.C[0];
      cg.segment(o, m).setZero();
    } else {
      G.leftCols(k * nu).noalias() = qp.C[k] * Gamma.block((k - 1) * nx, 0, nx, k * nu);
      Cx.middleRows(o, m).noalias() = qp.C[k] * phi(k);
      cg.segment(o, m).noalias() = qp.C[k] * cst(k);
    }
    if (k < N) G.middleCols(k * nu, nu) = qp.D[k];
    for (int j = 0; j < m; ++j) {
      const int i = o + j;
      A(i, nU + i) = soft(i) ? 1.0 : 0.0;
      if (soft(i)) {
        A.row(ns + i).head(nU) = A.row(i).head(nU);
        A(ns + i, nU + i) = -1.0;
      } else {
        A.row(ns + i).head(nv).setZero();
      }
    }
  }
}

void Condenser::applyInitialState(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0,
                                  DenseQp* dense) {
  const int N = dims.N;
  dense->g.head(nU) = g0;
  dense->g.head(nU).noalias() += Gx * x0;
  shift = cg;
  shift.noalias() += Cx * x0;
  for (int k = 0; k <= N; ++k) {
    for (int j = 0; j < dims.ng[k]; ++j) {
      const int i = row0[k] + j;
      const double lo = qp.lg[k](j) - shift(i), hi = qp.ug[k](j) - shift(i);
      if (soft(i)) {
        dense->lbA(i) = lo;
        dense->ubA(i) = kInf;
        dense->lbA(ns + i) = -kInf;
        dense->ubA(ns + i) = hi;
      } else {
        dense->lbA(i) = lo;
        dense->ubA(i) = hi;
        dense->lbA(ns + i) = -kInf;
        dense->ubA(ns + i) = kInf;
      }
    }
  }
}

}  // namespace so3nmpc::qp::detail
