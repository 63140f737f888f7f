#include <algorithm>
#include <cmath>
#include <limits>

#include "riccati_workspace.hpp"

namespace so3nmpc::qp::detail {

namespace {

double infNorm(const Eigen::VectorXd& v) { return v.size() ? v.lpNorm<Eigen::Infinity>() : 0.0; }

void symmetrize(Eigen::MatrixXd& P) {
  for (Eigen::Index j = 0; j < P.cols(); ++j) {
    for (Eigen::Index i = j + 1; i < P.rows(); ++i) {
      const double s = 0.5 * (P(i, j) + P(j, i));
      P(i, j) = s;
      P(j, i) = s;
    }
  }
}

}  // namespace

RiccatiStage::RiccatiStage(int nx, int nu_in, int ng_in)
    : nu(nu_in), ng(ng_in), m(2 * nu_in + 4 * ng_in), llt(nu_in) {
  u.setZero(nu);
  x.setZero(nx);
  pi.setZero(nu > 0 ? nx : 0);
  t.setOnes(m);
  lam.setZero(m);
  mask.setZero(m);
  soft.setZero(ng);
  g.setZero(ng);
  lam_row.setZero(ng);
  rd_u.setZero(nu);
  rd_x.setZero(nx);
  rd_sl.setZero(ng);
  rd_su.setZero(ng);
  rp.setZero(m);
  rdyn.setZero(nu > 0 ? nx : 0);
  sigma.setZero(m);
  rc.setZero(m);
  w.setZero(m);
  dL.setOnes(ng);
  dU.setOnes(ng);
  rhoL.setZero(ng);
  rhoU.setZero(ng);
  omega.setZero(ng);
  what.setZero(ng);
  Rt.setZero(nu, nu);
  St.setZero(nu, nx);
  Qt.setZero(nx, nx);
  WC.setZero(ng, nx);
  WD.setZero(ng, nu);
  rhat.setZero(nu);
  qhat.setZero(nx);
  P.setZero(nx, nx);
  K.setZero(nu, nx);
  BtP.setZero(nu, nx);
  AK.setZero(nx, nx);
  PAK.setZero(nx, nx);
  RK.setZero(nu, nx);
  Re.setZero(nu, nu);
  Se.setZero(nu, nx);
  p.setZero(nx);
  kk.setZero(nu);
  v.setZero(nx);
  re.setZero(nu);
  du.setZero(nu);
  dx.setZero(nx);
  dpi.setZero(nu > 0 ? nx : 0);
  dt.setZero(m);
  dlam.setZero(m);
  dt_aff.setZero(m);
  dlam_aff.setZero(m);
  av.setZero(ng);
}

RiccatiNewton::RiccatiNewton(const OcpQpDims& d) : dims(d) {
  stages.reserve(d.N + 1);
  for (int k = 0; k <= d.N; ++k) stages.emplace_back(d.nx, k < d.N ? d.nu : 0, d.ng[k]);
}

RiccatiNewton::Measures RiccatiNewton::evaluate(const OcpQp& qp) {
  const int N = dims.N;
  double stat = 0.0, feas = 0.0, comp = 0.0, comp_max = 0.0, lam_max = 0.0, total = 0.0;
  int active = 0;
  for (int k = 0; k <= N; ++k) {
    RiccatiStage& s = stages[k];
    const int nu = s.nu, ng = s.ng;
    s.g.noalias() = qp.C[k] * s.x;
    if (nu > 0) s.g.noalias() += qp.D[k] * s.u;

    // Primal residuals c(y) - t of the four constraint segments.
    for (int i = 0; i < nu; ++i) {
      s.rp(i) = s.mask(i) > 0.0 ? s.u(i) - qp.lbu[k](i) - s.t(i) : 0.0;
      const int iu = s.oUb() + i;
      s.rp(iu) = s.mask(iu) > 0.0 ? qp.ubu[k](i) - s.u(i) - s.t(iu) : 0.0;
    }
    for (int j = 0; j < ng; ++j) {
      const int iL = s.oL() + j, iU = s.oU() + j, iSl = s.oSl() + j, iSu = s.oSu() + j;
      const double sl = s.mask(iSl) > 0.0 ? s.t(iSl) : 0.0;
      const double su = s.mask(iSu) > 0.0 ? s.t(iSu) : 0.0;
      s.rp(iL) = s.mask(iL) > 0.0 ? s.g(j) - qp.lg[k](j) + sl - s.t(iL) : 0.0;
      s.rp(iU) = s.mask(iU) > 0.0 ? qp.ug[k](j) - s.g(j) + su - s.t(iU) : 0.0;
      s.rd_sl(j) = s.mask(iSl) > 0.0 ? qp.l1[k](j) + qp.l2[k](j) * sl - s.lam(iL) - s.lam(iSl) : 0.0;
      s.rd_su(j) = s.mask(iSu) > 0.0 ? qp.l1[k](j) + qp.l2[k](j) * su - s.lam(iU) - s.lam(iSu) : 0.0;
    }

    // Lagrangian gradients. lam is zero on absent inequalities, so no masking is needed.
    s.lam_row = s.lam.segment(s.oL(), ng) - s.lam.segment(s.oU(), ng);
    if (nu > 0) {
      s.rd_u = qp.r[k] - s.lam.head(nu) + s.lam.segment(s.oUb(), nu);
      s.rd_u.noalias() += qp.R[k] * s.u;
      s.rd_u.noalias() += qp.S[k] * s.x;
      s.rd_u.noalias() += qp.B[k].transpose() * s.pi;
      s.rd_u.noalias() -= qp.D[k].transpose() * s.lam_row;
      s.rdyn = qp.b[k] - stages[k + 1].x;
      s.rdyn.noalias() += qp.A[k] * s.x;
      s.rdyn.noalias() += qp.B[k] * s.u;
      stat = std::max(stat, infNorm(s.rd_u));
      feas = std::max(feas, infNorm(s.rdyn));
    }
    if (k >= 1) {
      s.rd_x = qp.q[k] - stages[k - 1].pi;
      s.rd_x.noalias() += qp.Q[k] * s.x;
      s.rd_x.noalias() -= qp.C[k].transpose() * s.lam_row;
      if (nu > 0) {
        s.rd_x.noalias() += qp.S[k].transpose() * s.u;
        s.rd_x.noalias() += qp.A[k].transpose() * s.pi;
      }
      stat = std::max(stat, infNorm(s.rd_x));
    }
    stat = std::max({stat, infNorm(s.rd_sl), infNorm(s.rd_su)});
    feas = std::max(feas, infNorm(s.rp));
    comp += s.t.dot(s.lam);  // absent entries have lam = 0
    if (s.m > 0) {
      comp_max = std::max(comp_max, s.t.cwiseProduct(s.lam).maxCoeff());
      lam_max = std::max(lam_max, s.lam.maxCoeff());
    }
    active += static_cast<int>(s.mask.sum());
    total += s.rd_u.sum() + s.rd_x.sum() + s.rd_sl.sum() + s.rd_su.sum() + s.rp.sum() +
             s.rdyn.sum() + s.t.sum() + s.lam.sum();
  }
  Measures out;
  out.stationarity = stat;
  out.feasibility = feas;
  out.mu = active > 0 ? comp / active : 0.0;
  out.max_comp = comp_max;
  out.max_lam = lam_max;
  out.n_active = active;
  out.finite = std::isfinite(total + comp);
  return out;
}

bool RiccatiNewton::factorize(const OcpQp& qp) {
  const int N = dims.N;
  for (int k = N; k >= 0; --k) {
    RiccatiStage& s = stages[k];
    const int nu = s.nu, ng = s.ng;
    s.sigma = s.mask.cwiseProduct(s.lam.cwiseQuotient(s.t));
    // Effective row weights after eliminating the soft-row slacks.
    for (int j = 0; j < ng; ++j) {
      const int iL = s.oL() + j, iU = s.oU() + j, iSl = s.oSl() + j, iSu = s.oSu() + j;
      double wL = s.sigma(iL), wU = s.sigma(iU);
      if (s.mask(iSl) > 0.0) {
        s.dL(j) = qp.l2[k](j) + s.sigma(iL) + s.sigma(iSl);
        wL = s.sigma(iL) * (qp.l2[k](j) + s.sigma(iSl)) / s.dL(j);
      }
      if (s.mask(iSu) > 0.0) {
        s.dU(j) = qp.l2[k](j) + s.sigma(iU) + s.sigma(iSu);
        wU = s.sigma(iU) * (qp.l2[k](j) + s.sigma(iSu)) / s.dU(j);
      }
      s.omega(j) = wL + wU;
    }
    s.WC.noalias() = s.omega.asDiagonal() * qp.C[k];
    s.Qt = qp.Q[k];
    s.Qt.noalias() += qp.C[k].transpose() * s.WC;
    if (k == N) {
      s.P = s.Qt;
      continue;
    }
    const RiccatiStage& next = stages[k + 1];
    s.WD.noalias() = s.omega.asDiagonal() * qp.D[k];
    s.Rt = qp.R[k];
    s.Rt.diagonal() += s.sigma.head(nu) + s.sigma.segment(s.oUb(), nu);
    s.Rt.noalias() += qp.D[k].transpose() * s.WD;
    s.St = qp.S[k];
    s.St.noalias() += qp.D[k].transpose() * s.WC;

    s.BtP.noalias() = qp.B[k].transpose() * next.P;
    s.Re = s.Rt;
    s.Re.noalias() += s.BtP * qp.B[k];
    s.llt.compute(s.Re);
    if (s.llt.info() != Eigen::Success) return false;
    if (k == 0) break;  // dx_0 = 0: stage 0 needs no feedback gain and no P_0
    s.Se = s.St;
    s.Se.noalias() += s.BtP * qp.A[k];
    s.K = s.Se;
    s.llt.solveInPlace(s.K);
    s.K = -s.K;
    // P = [I; K]' [Qt St'; St Rt] [I; K] + (A + B K)' P+ (A + B K): a sum of PSD terms, unlike
    // Qt + A'P+A - Se' Re^-1 Se, whose cancellation loses P's small eigenvalues when barrier
    // weights are huge near convergence.
    s.AK = qp.A[k];
    s.AK.noalias() += qp.B[k] * s.K;
    s.PAK.noalias() = next.P * s.AK;
    s.P = s.Qt;
    s.P.noalias() += s.AK.transpose() * s.PAK;
    s.RK.noalias() = s.Rt * s.K;
    s.RK += s.St;
    s.P.noalias() += s.K.transpose() * s.RK;
    s.P.noalias() += s.St.transpose() * s.K;
    symmetrize(s.P);
  }
  return true;
}

void RiccatiNewton::solve(const OcpQp& qp) {
  const int N = dims.N;
  // Right-hand sides with the soft-row slacks eliminated (see docs/qp.md).
  for (int k = 0; k <= N; ++k) {
    RiccatiStage& s = stages[k];
    const int nu = s.nu, ng = s.ng;
    s.w = s.mask.cwiseProduct((-s.rc).cwiseQuotient(s.t)) - s.sigma.cwiseProduct(s.rp);
    for (int j = 0; j < ng; ++j) {
      const int iL = s.oL() + j, iU = s.oU() + j, iSl = s.oSl() + j, iSu = s.oSu() + j;
      double hatL = s.w(iL), hatU = s.w(iU);
      if (s.mask(iSl) > 0.0) {
        s.rhoL(j) = -s.rd_sl(j) + s.w(iL) + s.w(iSl);
        hatL -= s.sigma(iL) * s.rhoL(j) / s.dL(j);
      }
      if (s.mask(iSu) > 0.0) {
        s.rhoU(j) = -s.rd_su(j) + s.w(iU) + s.w(iSu);
        hatU -= s.sigma(iU) * s.rhoU(j) / s.dU(j);
      }
      s.what(j) = hatL - hatU;
    }
    s.qhat = s.rd_x;
    s.qhat.noalias() -= qp.C[k].transpose() * s.what;
    if (nu > 0) {
      s.rhat = s.rd_u - s.w.head(nu) + s.w.segment(s.oUb(), nu);
      s.rhat.noalias() -= qp.D[k].transpose() * s.what;
    }
  }

  // Backward sweep of the affine terms.
  stages[N].p = stages[N].qhat;
  for (int k = N - 1; k >= 0; --k) {
    RiccatiStage& s = stages[k];
    const RiccatiStage& next = stages[k + 1];
    s.v = next.p;
    s.v.noalias() += next.P * s.rdyn;
    s.re = s.rhat;
    s.re.noalias() += qp.B[k].transpose() * s.v;
    s.kk = -s.re;
    s.llt.solveInPlace(s.kk);
    if (k >= 1) {
      s.p = s.qhat;
      s.p.noalias() += qp.A[k].transpose() * s.v;
      s.p.noalias() += s.K.transpose() * s.re;
    }
  }

  // Forward sweep: states, inputs and dynamics multipliers.
  stages[0].dx.setZero();
  for (int k = 0; k < N; ++k) {
    RiccatiStage& s = stages[k];
    RiccatiStage& next = stages[k + 1];
    s.du = s.kk;
    if (k >= 1) s.du.noalias() += s.K * s.dx;
    next.dx = s.rdyn;
    next.dx.noalias() += qp.A[k] * s.dx;
    next.dx.noalias() += qp.B[k] * s.du;
    s.dpi = next.p;
    s.dpi.noalias() += next.P * next.dx;
  }

  // Slack, inequality-slack and multiplier directions.
  for (int k = 0; k <= N; ++k) {
    RiccatiStage& s = stages[k];
    const int nu = s.nu, ng = s.ng;
    s.av.noalias() = qp.C[k] * s.dx;
    if (nu > 0) s.av.noalias() += qp.D[k] * s.du;
    s.dt.head(nu) = s.du + s.rp.head(nu);
    s.dt.segment(s.oUb(), nu) = -s.du + s.rp.segment(s.oUb(), nu);
    for (int j = 0; j < ng; ++j) {
      const int iL = s.oL() + j, iU = s.oU() + j, iSl = s.oSl() + j, iSu = s.oSu() + j;
      const double dsl = s.mask(iSl) > 0.0 ? (s.rhoL(j) - s.sigma(iL) * s.av(j)) / s.dL(j) : 0.0;
      const double dsu = s.mask(iSu) > 0.0 ? (s.rhoU(j) + s.sigma(iU) * s.av(j)) / s.dU(j) : 0.0;
      s.dt(iL) = s.av(j) + dsl + s.rp(iL);
      s.dt(iU) = -s.av(j) + dsu + s.rp(iU);
      s.dt(iSl) = dsl;
      s.dt(iSu) = dsu;
    }
    s.dt = s.dt.cwiseProduct(s.mask);
    s.dlam = s.mask.cwiseProduct((-s.rc - s.lam.cwiseProduct(s.dt)).cwiseQuotient(s.t));
  }
}

double RiccatiNewton::maxStep() const {
  double alpha = std::numeric_limits<double>::infinity();
  for (const RiccatiStage& s : stages) {
    for (int i = 0; i < s.m; ++i) {
      if (s.mask(i) <= 0.0) continue;
      if (s.dt(i) < 0.0) alpha = std::min(alpha, -s.t(i) / s.dt(i));
      if (s.dlam(i) < 0.0) alpha = std::min(alpha, -s.lam(i) / s.dlam(i));
    }
  }
  return alpha;
}

}  // namespace so3nmpc::qp::detail
