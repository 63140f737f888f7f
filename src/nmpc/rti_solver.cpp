#include "so3nmpc/nmpc/rti_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"

namespace so3nmpc::nmpc {

namespace {

using ocp::kMaxNdx;
using ocp::kMaxStageResiduals;
/// Residual Jacobian in the solver's coordinates (ny x ndx).
using StageJdx =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxStageResiduals, kMaxNdx>;
using TerminalJdx = Eigen::Matrix<double, ocp::kTerminalResiduals, Eigen::Dynamic, 0,
                                  ocp::kTerminalResiduals, kMaxNdx>;
using ConstraintJdx =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, ocp::kMaxNodeConstraints, kMaxNdx>;
/// ndx x 12 and ndx x n products of the tangent-space dynamics.
using DiffTimesA = Eigen::Matrix<double, Eigen::Dynamic, ocp::kNx, 0, kMaxNdx, ocp::kNx>;

RtiSettings checked(const RtiSettings& s) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("RtiSettings: " + err);
  return s;
}

std::unique_ptr<qp::OcpQpSolver> makeSolver(const std::string& name, const qp::OcpQpDims& d) {
  try {
    return qp::makeOcpQpSolver(name, d);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("RtiSettings: qp_solver: ") + e.what());
  }
}

double seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

bool usableQpStatus(qp::QpStatus s) {
  return s == qp::QpStatus::kSolved || s == qp::QpStatus::kIterationLimit;
}

std::unique_ptr<qp::OcpQpSolver> nonNull(std::unique_ptr<qp::OcpQpSolver> p) {
  if (!p) throw std::invalid_argument("RtiSolver: the QP solver must not be null");
  return p;
}

}  // namespace

qp::OcpQpDims RtiSolver::qpDims(const ocp::AttitudeOcp& ocp) {
  qp::OcpQpDims d;
  d.N = ocp.N();
  d.nx = ocp.ndx();
  d.nu = ocp.nu();
  d.ng.resize(static_cast<std::size_t>(ocp.N() + 1));
  for (int k = 0; k <= ocp.N(); ++k) d.ng[static_cast<std::size_t>(k)] = ocp.constraintCount(k);
  return d;
}

RtiSolver::RtiSolver(const ocp::AttitudeOcp& ocp, const RtiSettings& s)
    : RtiSolver(ocp, s, makeSolver(checked(s).qp_solver, qpDims(ocp))) {}

RtiSolver::RtiSolver(const ocp::AttitudeOcp& ocp, const RtiSettings& s,
                     std::unique_ptr<qp::OcpQpSolver> qp_solver)
    : ocp_(&ocp),
      space_(&ocp.stateSpace()),
      settings_(checked(s)),
      N_(ocp.N()),
      nu_(ocp.nu()),
      ndx_(ocp.ndx()),
      params_(static_cast<std::size_t>(N_ + 1), ocp.hoverParams(ocp.vehicle().mass() * kGravity)),
      x_(static_cast<std::size_t>(N_ + 1), Vec12::Zero()),
      u_(static_cast<std::size_t>(N_), RotorVec::Zero(ocp.nu())),
      dims_(qpDims(ocp)),
      qp_(dims_),
      sol_(dims_),
      qp_solver_(nonNull(std::move(qp_solver))),
      last_good_u0_(RotorVec::Zero(ocp.nu())),
      dx0_(ocp::TangentVec::Zero(ocp.ndx())) {}

RtiSolver::~RtiSolver() = default;

bool RtiSolver::setNodeParams(int k, const ocp::NodeParams& p) {
  if (k < 0 || k > N_ || !ocp_->isUsable(p)) return false;
  params_[static_cast<std::size_t>(k)] = p;
  return true;
}

bool RtiSolver::initialize(const Vec12& x) {
  RotorVec u = params_[0].u_ss;
  bool clipped = false;
  clipToBounds(&u, params_[0], &clipped);
  return initialize(x, u);
}

bool RtiSolver::initialize(const Vec12& x, const RotorVec& u) {
  if (!x.allFinite() || !so3::isRotation(attitudeOf(x), 1e-6) || u.size() != nu_ ||
      !u.allFinite()) {
    return false;
  }
  x_[0] = x;
  for (int k = 0; k < N_; ++k) {
    u_[static_cast<std::size_t>(k)] = u;
    Vec12 next;
    if (!ocp_->dynamics(x_[static_cast<std::size_t>(k)], u, &next) || !next.allFinite()) {
      return false;
    }
    x_[static_cast<std::size_t>(k + 1)] = next;
  }
  last_good_x_hat_ = x;
  initialized_ = true;
  prepared_ = false;
  needs_shift_ = false;
  qp_solver_->resetWarmStart();
  return true;
}

void RtiSolver::resetWarmStart() { qp_solver_->resetWarmStart(); }

void RtiSolver::setShiftIntervals(int m) { settings_.shift_intervals = std::clamp(m, 0, N_); }

void RtiSolver::reset() {
  initialized_ = false;
  prepared_ = false;
  needs_shift_ = false;
  have_good_u0_ = false;
  qp_solver_->resetWarmStart();
}

void RtiSolver::shift(int m) {
  m = std::clamp(m, 0, N_);
  if (m == 0) return;
  for (int k = 0; k + m <= N_; ++k)
    x_[static_cast<std::size_t>(k)] = x_[static_cast<std::size_t>(k + m)];
  for (int k = 0; k + m < N_; ++k)
    u_[static_cast<std::size_t>(k)] = u_[static_cast<std::size_t>(k + m)];
  // The new tail holds the last thrusts and is simulated, so it has no defect.
  const RotorVec u_last = u_[static_cast<std::size_t>(N_ - 1)];
  for (int k = N_ - m; k < N_; ++k) {
    RotorVec u = u_last;
    bool clipped = false;
    clipToBounds(&u, params_[static_cast<std::size_t>(k)], &clipped);
    u_[static_cast<std::size_t>(k)] = u;
    Vec12 next;
    if (ocp_->dynamics(x_[static_cast<std::size_t>(k)], u, &next) && next.allFinite()) {
      x_[static_cast<std::size_t>(k + 1)] = next;
    } else {
      x_[static_cast<std::size_t>(k + 1)] = x_[static_cast<std::size_t>(k)];
    }
  }
}

bool RtiSolver::linearize() {
  const bool euclid = space_->isEuclidean();
  const ocp::TangentVec zero = ocp::TangentVec::Zero(ndx_);
  Vec12 xf;
  Mat12 A;
  Mat12xU B;
  ocp::IntegrateJacobian T;
  ocp::DiffJacobian J1;
  DiffTimesA J1A;
  ocp::TangentVec defect;
  ocp::StageResidual r;
  ocp::StageJx Jx;
  ocp::StageJu Ju;
  StageJdx Jdx;
  ocp::TerminalResidual rN;
  ocp::TerminalJx JxN;
  TerminalJdx JdxN;
  ocp::ConstraintVec g;
  ocp::ConstraintJx G;
  ocp::ConstraintBounds cb;
  bool ok = true;
  double cost = 0.0;
  for (int k = 0; k <= N_; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    const ocp::NodeParams& p = params_[kk];
    const Vec12& xk = x_[kk];
    if (!euclid) space_->jacobianIntegrate(xk, zero, &T);
    if (k < N_) {
      ok = ocp_->dynamics(xk, u_[kk], &xf, &A, &B) && ok;
      if (euclid) {
        qp_.A[kk] = A;
        qp_.B[kk] = B;
        qp_.b[kk] = xf - x_[kk + 1];
      } else {
        space_->jacobianDiff(x_[kk + 1], xf, nullptr, &J1);
        J1A.noalias() = J1 * A;
        qp_.A[kk].noalias() = J1A * T;
        qp_.B[kk].noalias() = J1 * B;
        space_->diff(x_[kk + 1], xf, &defect);
        qp_.b[kk] = defect;
      }
      ok = ok && xf.allFinite();
      ocp_->stageResidual(p, xk, u_[kk], &r, &Jx, &Ju);
      if (euclid) {
        Jdx = Jx;
      } else {
        Jdx.noalias() = Jx * T;
      }
      qp_.Q[kk].noalias() = 2.0 * Jdx.transpose() * Jdx;
      qp_.S[kk].noalias() = 2.0 * Ju.transpose() * Jdx;
      qp_.R[kk].noalias() = 2.0 * Ju.transpose() * Ju;
      qp_.q[kk].noalias() = 2.0 * Jdx.transpose() * r;
      qp_.r[kk].noalias() = 2.0 * Ju.transpose() * r;
      qp_.lbu[kk] = p.f_min - u_[kk];
      qp_.ubu[kk] = p.f_max - u_[kk];
      ok = ok && r.allFinite();
      cost += r.squaredNorm();
    } else {
      ocp_->terminalResidual(p, xk, &rN, &JxN);
      if (euclid) {
        JdxN = JxN;
      } else {
        JdxN.noalias() = JxN * T;
      }
      qp_.Q[kk].noalias() = 2.0 * JdxN.transpose() * JdxN;
      qp_.q[kk].noalias() = 2.0 * JdxN.transpose() * rN;
      ok = ok && rN.allFinite();
      cost += rN.squaredNorm();
    }
    const int ng = dims_.ng[kk];
    if (ng > 0) {
      ocp_->constraints(k, xk, &g, &G);
      ocp_->constraintBounds(k, p, &cb);
      if (euclid) {
        qp_.C[kk] = G;
      } else {
        qp_.C[kk].noalias() = G * T;
      }
      qp_.D[kk].setZero();
      qp_.lg[kk] = cb.lower - g;
      qp_.ug[kk] = cb.upper - g;
      qp_.l1[kk] = cb.l1;
      qp_.l2[kk] = cb.l2;
      ok = ok && g.allFinite();
      for (int i = 0; i < ng; ++i) {
        const double s = std::max({0.0, cb.lower(i) - g(i), g(i) - cb.upper(i)});
        cost += cb.l1(i) * s + 0.5 * cb.l2(i) * s * s;
      }
    }
  }
  cost_at_linearization_ = cost;
  return ok;
}

bool RtiSolver::prepare() {
  const Clock::time_point t0 = Clock::now();
  prepared_ = false;
  if (!initialized_) return false;
  if (needs_shift_) {
    shift(settings_.shift_intervals);
    needs_shift_ = false;
  }
  bool ok = linearize();
  if (!ok) {
    // The iterate cannot be linearised (it should never happen: every update is checked);
    // restart from the last accepted measurement rather than feed the QP garbage.
    ok = initialize(last_good_x_hat_) && linearize();
  }
  if (ok) {
    qp_solver_->prepare(qp_);
    prepared_ = true;
  }
  last_prepare_s_ = seconds(Clock::now() - t0);
  return ok;
}

bool RtiSolver::checkState(const Vec12& x_hat, Vec12* x_used, bool* projected) const {
  *projected = false;
  if (!x_hat.allFinite()) return false;
  const Mat3 R = attitudeOf(x_hat);
  if (!(R.determinant() > 0.0)) return false;
  const double err = so3::orthonormalityError(R);
  if (!(err <= settings_.projection_tolerance)) return false;
  const Vec3 w = rateOf(x_hat);
  const Vec3& wmax = ocp_->omegaMax();
  if ((w.cwiseAbs().array() > settings_.rate_sanity_factor * wmax.array()).any()) return false;
  *x_used = x_hat;
  if (err > settings_.orthonormality_tolerance) {
    *x_used = packAttitude(so3::project(R), w);
    *projected = true;
  }
  return true;
}

void RtiSolver::clipToBounds(RotorVec* u, const ocp::NodeParams& p, bool* clipped) const {
  for (int i = 0; i < nu_; ++i) {
    const double c = std::clamp((*u)(i), p.f_min(i), p.f_max(i));
    if (std::abs(c - (*u)(i)) > settings_.clip_tolerance) *clipped = true;
    (*u)(i) = c;
  }
}

void RtiSolver::safeCommand(RotorVec* u0) const {
  *u0 = have_good_u0_ ? last_good_u0_ : params_[0].u_ss;
  for (int i = 0; i < nu_; ++i) {
    if (!std::isfinite((*u0)(i))) (*u0)(i) = params_[0].f_min(i);
  }
  bool clipped = false;
  clipToBounds(u0, params_[0], &clipped);
}

double RtiSolver::applyStep() {
  double step = 0.0;
  ocp::TangentVec d;
  for (int k = 1; k <= N_; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    d = sol_.x[kk];
    space_->integrate(x_[kk], d, &x_[kk]);
    step = std::max(step, d.cwiseAbs().maxCoeff());
  }
  for (int k = 0; k < N_; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    u_[kk] += sol_.u[kk];
    step = std::max(step, sol_.u[kk].cwiseAbs().maxCoeff());
    // An iteration-limited QP may end slightly outside the hard bounds; the iterate may not.
    bool ignored = false;
    clipToBounds(&u_[kk], params_[kk], &ignored);
  }
  return step;
}

const RtiResult& RtiSolver::feedback(const Vec12& x_hat, RotorVec* u0) {
  const Clock::time_point t0 = Clock::now();
  result_ = RtiResult{};
  result_.prepare_time_s = last_prepare_s_;
  u0->resize(nu_);
  Vec12 x_used;
  bool projected = false;
  if (!checkState(x_hat, &x_used, &projected)) {
    // Never let the bad state reach the iterate or the QP.
    safeCommand(u0);
    result_.status = ControlStatus::kInvalidInput;
    needs_shift_ = initialized_;
    result_.feedback_time_s = seconds(Clock::now() - t0);
    return result_;
  }
  result_.projected = projected;
  if (!initialized_) {
    initialize(x_used);
    prepare();
  }
  if (!prepared_) {
    safeCommand(u0);
    result_.status = ControlStatus::kFallback;
    needs_shift_ = true;
    result_.feedback_time_s = seconds(Clock::now() - t0);
    return result_;
  }
  last_good_x_hat_ = x_used;
  space_->diff(x_[0], x_used, &dx0_);

  const int max_iter =
      settings_.run_to_convergence ? settings_.max_iterations : settings_.iterations_per_step;
  bool converged = false;
  bool failed = false;
  Clock::duration last_iteration{0};
  for (int it = 0; it < max_iter; ++it) {
    const Clock::time_point ti = Clock::now();
    if (it > 0) {
      // Further Gauss-Newton iterations at the same measurement: x_0 already equals x_hat.
      if (!linearize()) {
        failed = true;
        break;
      }
      qp_solver_->prepare(qp_);
      dx0_.setZero(ndx_);
    }
    const qp::QpStatus st = qp_solver_->solve(dx0_, &sol_);
    result_.qp_status = st;
    result_.qp_iterations += sol_.iterations;
    bool finite = usableQpStatus(st);
    for (int k = 0; finite && k <= N_; ++k)
      finite = sol_.x[static_cast<std::size_t>(k)].allFinite();
    for (int k = 0; finite && k < N_; ++k) finite = sol_.u[static_cast<std::size_t>(k)].allFinite();
    if (!finite) {
      failed = true;
      break;
    }
    result_.step_norm = applyStep();
    x_[0] = x_used;
    ++result_.sqp_iterations;
    result_.objective = cost_at_linearization_ + sol_.objective;
    result_.max_slack = sol_.max_slack;
    result_.relaxed_rows = sol_.relaxed_rows;
    if (st == qp::QpStatus::kIterationLimit) break;
    if (result_.step_norm < settings_.step_tolerance) {
      converged = true;
      break;
    }
    last_iteration = Clock::now() - ti;
    if (settings_.feedback_budget_s > 0.0 &&
        seconds(Clock::now() - t0 + last_iteration) > settings_.feedback_budget_s) {
      break;
    }
  }
  needs_shift_ = true;

  if (result_.sqp_iterations == 0) {
    // The QP failed outright: safe command, cold start next time, iterate untouched.
    safeCommand(u0);
    qp_solver_->resetWarmStart();
    result_.status = ControlStatus::kFallback;
    result_.feedback_time_s = seconds(Clock::now() - t0);
    return result_;
  }
  if (failed) qp_solver_->resetWarmStart();
  *u0 = u_[0];
  bool clipped = false;
  clipToBounds(u0, params_[0], &clipped);
  result_.clipped = clipped;
  last_good_u0_ = *u0;
  have_good_u0_ = true;

  const bool stopped_early =
      settings_.run_to_convergence ? !converged : (failed || result_.sqp_iterations < max_iter);
  if (result_.qp_status == qp::QpStatus::kIterationLimit || stopped_early) {
    result_.status = ControlStatus::kIterationLimit;
  } else if (result_.max_slack > settings_.relaxed_tolerance) {
    result_.status = ControlStatus::kRelaxed;
  } else {
    result_.status = ControlStatus::kOk;
  }
  result_.feedback_time_s = seconds(Clock::now() - t0);
  return result_;
}

double RtiSolver::objective() const {
  double c = 0.0;
  for (int k = 0; k < N_; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    c += ocp_->stageCost(params_[kk], x_[kk], u_[kk]) +
         ocp_->constraintPenalty(k, params_[kk], x_[kk]);
  }
  const std::size_t nn = static_cast<std::size_t>(N_);
  return c + ocp_->terminalCost(params_[nn], x_[nn]) +
         ocp_->constraintPenalty(N_, params_[nn], x_[nn]);
}

double RtiSolver::maxDefect() const {
  double m = 0.0;
  Vec12 xf;
  ocp::TangentVec d;
  for (int k = 0; k < N_; ++k) {
    const std::size_t kk = static_cast<std::size_t>(k);
    ocp_->dynamics(x_[kk], u_[kk], &xf);
    space_->diff(x_[kk + 1], xf, &d);
    m = std::max(m, d.cwiseAbs().maxCoeff());
  }
  return m;
}

}  // namespace so3nmpc::nmpc
