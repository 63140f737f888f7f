// The x0-independent part of condensing: O(N^2) block recursions, no dense inverses.
#include <algorithm>
#include <limits>
#include <utility>

#include "condensing_workspace.hpp"

namespace so3nmpc::qp::detail {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

using Stride = Eigen::OuterStride<>;

/// Gamma's block rows k >= 1 (Gamma_{k+1,j} = A_k Gamma_{k,j}) and the Hessian's input blocks
/// by the adjoint sweep, with the stage blocks as compile-time-sized maps (NX x NX, NX x NU) and
/// coefficient-based (lazy) products: Eigen then unrolls and vectorises every small product
/// instead of packing it for GEMM (which it picks for NX + NU + NX > 20), and that packing
/// dominated the build. Dynamic NX/NU is the general fallback.
template <int NX, int NU, typename MatXU, typename MatU>
void gammaAndHessian(const OcpQp& qp, Eigen::MatrixXd& Gamma, Eigen::MatrixXd& H, MatXU& W,
                     MatXU& Wn, MatU& Hij) {
  using MatX = Eigen::Matrix<double, NX, NX>;
  using MatUX = Eigen::Matrix<double, NU, NX>;
  const int N = qp.dims.N, nx = qp.dims.nx, nu = qp.dims.nu;
  const Eigen::Index ldg = Gamma.outerStride(), ldh = H.outerStride();
  auto gam = [&](int k, int j) {  // block (k-1, j), k >= 1
    return Eigen::Map<MatXU, 0, Stride>(Gamma.data() + j * nu * ldg + (k - 1) * nx, nx, nu,
                                         Stride(ldg));
  };
  auto hblk = [&](int i, int j) {
    return Eigen::Map<MatU, 0, Stride>(H.data() + j * nu * ldh + i * nu, nu, nu, Stride(ldh));
  };
  auto A = [&](int k) { return Eigen::Map<const MatX>(qp.A[k].data(), nx, nx); };
  auto Q = [&](int k) { return Eigen::Map<const MatX>(qp.Q[k].data(), nx, nx); };
  auto B = [&](int k) { return Eigen::Map<const MatXU>(qp.B[k].data(), nx, nu); };
  auto S = [&](int k) { return Eigen::Map<const MatUX>(qp.S[k].data(), nu, nx); };

  for (int k = 1; k < N; ++k) {
    const auto Ak = A(k);
    for (int j = 0; j < k; ++j) gam(k + 1, j).noalias() = Ak.lazyProduct(gam(k, j));
    gam(k + 1, k) = B(k);
  }
  for (int j = 0; j < N; ++j) {
    W.noalias() = Q(N).lazyProduct(gam(N, j));
    for (int i = N - 1; i > j; --i) {
      const auto Gij = gam(i, j);
      Hij.noalias() = S(i).lazyProduct(Gij);
      Hij.noalias() += B(i).transpose().lazyProduct(W);
      hblk(i, j) = Hij;
      hblk(j, i) = Hij.transpose();
      Wn.noalias() = Q(i).lazyProduct(Gij);
      Wn.noalias() += A(i).transpose().lazyProduct(W);
      W = Wn;
    }
    Hij = Eigen::Map<const MatU>(qp.R[j].data(), nu, nu);
    Hij.noalias() += B(j).transpose().lazyProduct(W);
    hblk(j, j) = 0.5 * (Hij + Hij.transpose());  // exact symmetry for the dense solver's check
  }
}

template <int NX, int NU>
void gammaAndHessianFixed(const OcpQp& qp, Eigen::MatrixXd& Gamma, Eigen::MatrixXd& H) {
  Eigen::Matrix<double, NX, NU> W, Wn;
  Eigen::Matrix<double, NU, NU> Hij;
  gammaAndHessian<NX, NU>(qp, Gamma, H, W, Wn, Hij);
}

/// The (NX, NU) pairs of the airframes (4, 6, 8 rotors) and state spaces (ndx 12 or 6) get a
/// fixed-size kernel; any other size runs the dynamic one on the preallocated W, Wn, Hij.
void gammaAndHessianDispatch(const OcpQp& qp, Eigen::MatrixXd& Gamma, Eigen::MatrixXd& H,
                             Eigen::MatrixXd& W, Eigen::MatrixXd& Wn, Eigen::MatrixXd& Hij) {
  const int nx = qp.dims.nx, nu = qp.dims.nu;
  if (nx == 12 && nu == 4) return gammaAndHessianFixed<12, 4>(qp, Gamma, H);
  if (nx == 12 && nu == 6) return gammaAndHessianFixed<12, 6>(qp, Gamma, H);
  if (nx == 12 && nu == 8) return gammaAndHessianFixed<12, 8>(qp, Gamma, H);
  if (nx == 6 && nu == 4) return gammaAndHessianFixed<6, 4>(qp, Gamma, H);
  if (nx == 6 && nu == 6) return gammaAndHessianFixed<6, 6>(qp, Gamma, H);
  if (nx == 6 && nu == 8) return gammaAndHessianFixed<6, 8>(qp, Gamma, H);
  gammaAndHessian<Eigen::Dynamic, Eigen::Dynamic>(qp, Gamma, H, W, Wn, Hij);
}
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
  Hnu.setZero(nu, nu);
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
  auto phi = [&](int k) { return Phi.block((k - 1) * nx, 0, nx, nx); };
  auto cst = [&](int k) { return c.segment((k - 1) * nx, nx); };

  // State sensitivities: Phi and c per stage; Gamma together with the Hessian below.
  Phi.topRows(nx) = qp.A[0];
  Gamma.block(0, 0, nx, nu) = qp.B[0];
  c.head(nx) = qp.b[0];
  for (int k = 1; k < N; ++k) {
    Phi.middleRows(k * nx, nx).noalias() =
        qp.A[k].lazyProduct(Phi.middleRows((k - 1) * nx, nx));
    c.segment(k * nx, nx) = qp.b[k];
    c.segment(k * nx, nx).noalias() += qp.A[k].lazyProduct(c.segment((k - 1) * nx, nx));
  }

  // Hessian, column block j: W_{i,j} = sum_{k>i} (A_{k-1}..A_{i+1})' Q_k Gamma_{k,j}, swept
  // backwards; H_ij = S_i Gamma_ij + B_i' W_ij (i > j), H_jj = R_j + B_j' W_jj.
  gammaAndHessianDispatch(qp, Gamma, dense->H, W, Wn, Hnu);

  // Gradient g0 + Gx x0 by the adjoint sweep  P_i = Q_i Phi_i + A_i' P_{i+1}, same for p.
  P.noalias() = qp.Q[N].lazyProduct(phi(N));
  p = qp.q[N];
  p.noalias() += qp.Q[N].lazyProduct(cst(N));
  for (int i = N - 1; i >= 0; --i) {
    auto Gi = Gx.middleRows(i * nu, nu);
    auto gi = g0.segment(i * nu, nu);
    Gi.noalias() = qp.B[i].transpose().lazyProduct(P);
    gi = qp.r[i];
    gi.noalias() += qp.B[i].transpose().lazyProduct(p);
    if (i == 0) {
      Gi += qp.S[0];  // Phi_0 = I, c_0 = 0
      break;
    }
    Gi.noalias() += qp.S[i].lazyProduct(phi(i));
    gi.noalias() += qp.S[i].lazyProduct(cst(i));
    Pn.noalias() = qp.Q[i].lazyProduct(phi(i));
    Pn.noalias() += qp.A[i].transpose().lazyProduct(P);
    pn = qp.q[i];
    pn.noalias() += qp.Q[i].lazyProduct(cst(i));
    pn.noalias() += qp.A[i].transpose().lazyProduct(p);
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
      G.leftCols(k * nu).noalias() =
          qp.C[k].lazyProduct(Gamma.block((k - 1) * nx, 0, nx, k * nu));
      Cx.middleRows(o, m).noalias() = qp.C[k].lazyProduct(phi(k));
      cg.segment(o, m).noalias() = qp.C[k].lazyProduct(cst(k));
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
