#include "so3nmpc/ocp/attitude_ocp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"

namespace so3nmpc::ocp {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Index of b3's world-z entry in X = [b1 b2 b3 omega]: the cone reads b3^T e3 = X(8).
constexpr int kB3z = 8;

OcpSettings checked(const OcpSettings& s) {
  const std::string err = validate(s);
  if (!err.empty()) throw std::invalid_argument("OcpSettings: " + err);
  return s;
}

}  // namespace

AttitudeOcp::AttitudeOcp(const Vehicle& vehicle, const OcpSettings& s)
    : vehicle_(&vehicle),
      settings_(checked(s)),
      nu_(vehicle.rotorCount()),
      dt_(s.horizon_s / s.num_intervals),
      state_space_(makeStateSpace(s.state_space)),
      integrator_(vehicle, s.integrator) {
  for (int j = 0; j < 3; ++j) {
    const double lim = s.omega_max_rad_s(j);
    omega_max_(j) = lim > 0.0 ? lim : vehicle.params().omega_max_rad_s(j);
  }
  const OcpWeights& w = s.weights;
  sqrt_Q_R_ = w.Q_R.cwiseSqrt();
  sqrt_Q_omega_ = w.Q_omega.cwiseSqrt();
  sqrt_P_R_ = w.Q_R_terminal.cwiseSqrt();
  sqrt_P_omega_ = w.Q_omega_terminal.cwiseSqrt();
  sqrt_Q_T_ = std::sqrt(w.Q_T);
  sqrt_R_U_ = std::sqrt(w.R_U);
}

int AttitudeOcp::constraintCount(int k) const {
  if (k <= 0 || k > N()) return 0;
  int n = settings_.rate_constraints ? 3 : 0;
  if (k == N() && settings_.terminal_cone) ++n;
  return n;
}

NodeParams AttitudeOcp::hoverParams(double thrust_N) const {
  NodeParams p;
  p.thrust_N = thrust_N;
  p.u_ss = RotorVec::Constant(nu_, thrust_N / nu_);
  p.f_min = vehicle_->fMin();
  p.f_max = vehicle_->fMax();
  p.cone_cos_min = std::cos(settings_.cone_angle_rad);
  return p;
}

bool AttitudeOcp::isUsable(const NodeParams& p) const {
  if (p.u_ss.size() != nu_ || p.f_min.size() != nu_ || p.f_max.size() != nu_) return false;
  if (!so3::isRotation(p.R_d, 1e-6) || !p.omega_d.allFinite() || !std::isfinite(p.thrust_N)) {
    return false;
  }
  if (!p.u_ss.allFinite() || !p.f_min.allFinite() || !p.f_max.allFinite()) return false;
  if (!(p.cone_cos_min >= -1.0 && p.cone_cos_min <= 1.0)) return false;
  if (!(std::isfinite(p.input_weight_scale) && p.input_weight_scale > 0.0)) return false;
  return (p.f_min.array() <= p.f_max.array()).all();
}

bool AttitudeOcp::dynamics(const Vec12& x, const RotorVec& u, Vec12* x_next, Mat12* A,
                           Mat12xU* B) const {
  return integrator_.step(x, u, dt_, x_next, A, B);
}

void AttitudeOcp::stageResidual(const NodeParams& p, const Vec12& x, const RotorVec& u,
                                StageResidual* r, StageJx* J_x, StageJu* J_u) const {
  const int ny = stageResidualSize();
  const Mat3 R = attitudeOf(x);
  const Vec3 w_d = p.R_d * p.omega_d;  // desired rate in W
  Vec3 wR = sqrt_Q_R_;
  if (p.free_heading) wR.z() = 0.0;
  Vec3 wW = sqrt_Q_omega_;
  if (p.free_yaw_rate) wW.z() = 0.0;
  r->resize(ny);
  r->segment<3>(0) = wR.cwiseProduct(so3::attitudeError(R, p.R_d));
  r->segment<3>(3) = wW.cwiseProduct(rateOf(x) - R.transpose() * w_d);
  (*r)(6) = sqrt_Q_T_ * (u.sum() - p.thrust_N);
  r->tail(nu_) = (sqrt_R_U_ * p.input_weight_scale) * (u - p.u_ss);
  if (J_x) {
    // e_R is linear in the entries of R: e_R = bodyTangentOfChange(R_d) vec(R).
    J_x->setZero(ny, kNx);
    J_x->block<3, 9>(0, 0) = wR.asDiagonal() * bodyTangentOfChange(p.R_d);
    // (R^T w_d)_i = b_i . w_d.
    for (int i = 0; i < 3; ++i) {
      J_x->block<1, 3>(3 + i, 3 * i) = -wW(i) * w_d.transpose();
    }
    J_x->block<3, 3>(3, 9) = wW.asDiagonal();
  }
  if (J_u) {
    J_u->setZero(ny, nu_);
    J_u->row(6).setConstant(sqrt_Q_T_);
    J_u->bottomRows(nu_).diagonal().setConstant(sqrt_R_U_ * p.input_weight_scale);
  }
}

void AttitudeOcp::terminalResidual(const NodeParams& p, const Vec12& x, TerminalResidual* r,
                                   TerminalJx* J_x) const {
  const Mat3 R = attitudeOf(x);
  const Vec3 w_d = p.R_d * p.omega_d;
  Vec3 wR = sqrt_P_R_;
  if (p.free_heading) wR.z() = 0.0;
  Vec3 wW = sqrt_P_omega_;
  if (p.free_yaw_rate) wW.z() = 0.0;
  r->segment<3>(0) = wR.cwiseProduct(so3::attitudeError(R, p.R_d));
  r->segment<3>(3) = wW.cwiseProduct(rateOf(x) - R.transpose() * w_d);
  if (J_x) {
    J_x->setZero();
    J_x->block<3, 9>(0, 0) = wR.asDiagonal() * bodyTangentOfChange(p.R_d);
    for (int i = 0; i < 3; ++i) {
      J_x->block<1, 3>(3 + i, 3 * i) = -wW(i) * w_d.transpose();
    }
    J_x->block<3, 3>(3, 9) = wW.asDiagonal();
  }
}

void AttitudeOcp::constraints(int k, const Vec12& x, ConstraintVec* g, ConstraintJx* G) const {
  const int n = constraintCount(k);
  g->resize(n);
  if (G) G->setZero(n, kNx);
  int row = 0;
  if (n > 0 && settings_.rate_constraints) {
    g->segment<3>(0) = rateOf(x);
    if (G) G->block<3, 3>(0, 9).setIdentity();
    row = 3;
  }
  if (k == N() && settings_.terminal_cone) {
    (*g)(row) = x(kB3z);
    if (G) (*G)(row, kB3z) = 1.0;
  }
}

void AttitudeOcp::constraintBounds(int k, const NodeParams& p, ConstraintBounds* b) const {
  const int n = constraintCount(k);
  b->lower.resize(n);
  b->upper.resize(n);
  b->l1.resize(n);
  b->l2.resize(n);
  int row = 0;
  if (n > 0 && settings_.rate_constraints) {
    b->lower.segment<3>(0) = -omega_max_;
    b->upper.segment<3>(0) = omega_max_;
    b->l1.segment<3>(0).setConstant(settings_.rate_penalty.l1);
    b->l2.segment<3>(0).setConstant(settings_.rate_penalty.l2);
    row = 3;
  }
  if (k == N() && settings_.terminal_cone) {
    b->lower(row) = p.cone_cos_min;
    b->upper(row) = kInf;
    b->l1(row) = settings_.cone_penalty.l1;
    b->l2(row) = settings_.cone_penalty.l2;
  }
}

double AttitudeOcp::stageCost(const NodeParams& p, const Vec12& x, const RotorVec& u) const {
  StageResidual r;
  stageResidual(p, x, u, &r);
  return r.squaredNorm();
}

double AttitudeOcp::terminalCost(const NodeParams& p, const Vec12& x) const {
  TerminalResidual r;
  terminalResidual(p, x, &r);
  return r.squaredNorm();
}

double AttitudeOcp::constraintPenalty(int k, const NodeParams& p, const Vec12& x) const {
  ConstraintVec g;
  constraints(k, x, &g);
  ConstraintBounds b;
  constraintBounds(k, p, &b);
  double sum = 0.0;
  for (int i = 0; i < g.size(); ++i) {
    const double s = std::max({0.0, b.lower(i) - g(i), g(i) - b.upper(i)});
    sum += b.l1(i) * s + 0.5 * b.l2(i) * s * s;
  }
  return sum;
}

}  // namespace so3nmpc::ocp
