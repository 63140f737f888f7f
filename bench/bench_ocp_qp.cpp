// The two OcpQp routes on NMPC-shaped problems: condensing + dense active set (the paper's
// route) and the Riccati interior-point method. nx = 12 (the [b1 b2 b3 omega] embedding),
// nu = 6 (Firefly hexacopter thrusts), N = 5, 10, 20, 40, 3 soft rate rows per stage and the
// soft terminal cone row, linearised with the real integrator along a tumbling trajectory so
// thrust bounds are active and some rate rows relax.
//
// Args: solver id, N. Solver ids: 0 condensing (presolve in prepare, the default),
// 1 condensing without presolve, 2 riccati (cold IPM), 3 riccati with warm start.
// Run: build/bench/bench_ocp_qp --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <array>
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "so3nmpc/integrator/attitude_integrator.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "so3nmpc/model/vehicle.hpp"
#include "so3nmpc/qp/condensing_solver.hpp"
#include "so3nmpc/qp/riccati_solver.hpp"

using namespace so3nmpc;
using namespace so3nmpc::qp;

namespace {

constexpr double kDt = 0.005;  // the paper's 50 ms horizon over N = 10
constexpr double kOmegaMax = 3.0;

/// Gauss-Newton QP of the attitude OCP (weights of ocp/ocp_settings.hpp) linearised along the
/// trajectory from (R0, omega0) under constant nominal thrusts; states and inputs are deviations.
/// `shift` starts the linearisation that many intervals later on the same trajectory, as the
/// RTI scheme does from one control step to the next.
OcpQp nmpcProblem(int N, unsigned seed, int shift = 0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Vehicle vehicle(fireflyParams());
  const AttitudeIntegrator integ(vehicle);
  const int nu = vehicle.rotorCount();
  OcpQpDims d;
  d.N = N;
  d.nx = 12;
  d.nu = nu;
  d.ng.assign(N + 1, 3);
  d.ng[0] = 0;
  d.ng[N] = 4;
  OcpQp qp(d);

  const Vec3 axis = Vec3(n01(rng), n01(rng), n01(rng)).normalized();
  Vec12 x = packAttitude(so3::exp(0.8 * axis), Vec3(n01(rng), n01(rng), n01(rng)) * 2.5);
  const double hover = vehicle.hoverThrustPerRotor();
  RotorVec f_nom(nu);
  for (int i = 0; i < nu; ++i) f_nom(i) = hover + 0.3 * n01(rng);
  for (int i = 0; i < shift; ++i) {
    Vec12 x_next;
    integ.step(x, f_nom, kDt, &x_next);
    x = x_next;
  }

  // e_R = 1/2 vee(R - R') with R_d = I is linear in the column-major entries of R.
  Eigen::Matrix<double, 3, 12> JR = Eigen::Matrix<double, 3, 12>::Zero();
  JR(0, 5) = 0.5, JR(0, 7) = -0.5;  // R(2,1) - R(1,2)
  JR(1, 6) = 0.5, JR(1, 2) = -0.5;  // R(0,2) - R(2,0)
  JR(2, 1) = 0.5, JR(2, 3) = -0.5;  // R(1,0) - R(0,1)
  const Vec3 QR(400.0, 400.0, 100.0), Qw(2.0, 2.0, 1.0);
  const double QT = 20.0, RU = 1.0;
  const double T_d = nu * hover;

  Mat12 A;
  Mat12xU B(12, nu);
  for (int k = 0; k <= N; ++k) {
    const double scale = k == N ? 10.0 : 1.0;  // terminal weights
    Eigen::Matrix<double, 12, 12> Q = 2.0 * scale * JR.transpose() * QR.asDiagonal() * JR;
    Q.bottomRightCorner<3, 3>() += 2.0 * scale * Eigen::Matrix3d(Qw.asDiagonal());
    qp.Q[k] = Q;
    qp.q[k] = 2.0 * scale * JR.transpose() * QR.cwiseProduct(JR * x);
    qp.q[k].tail(3) += 2.0 * scale * Qw.cwiseProduct(x.tail<3>());
    if (k >= 1) {
      qp.C[k].topRightCorner(3, 3).setIdentity();
      qp.lg[k].head(3) = -Vec3::Constant(kOmegaMax) - x.tail<3>();
      qp.ug[k].head(3) = Vec3::Constant(kOmegaMax) - x.tail<3>();
      qp.l1[k].head(3).setConstant(100.0);
      qp.l2[k].head(3).setConstant(10.0);
    }
    if (k == N) {
      qp.C[N](3, 8) = 1.0;  // b3' e3 >= cos 60 deg
      qp.lg[N](3) = std::cos(M_PI / 3.0) - x(8);
      qp.l1[N](3) = 100.0;
      qp.l2[N](3) = 100.0;
      break;
    }
    qp.R[k] = 2.0 * (RU * Eigen::MatrixXd::Identity(nu, nu) + QT * Eigen::MatrixXd::Ones(nu, nu));
    qp.r[k] = 2.0 * (RU * (f_nom.array() - hover) + QT * (f_nom.sum() - T_d)).matrix();
    qp.lbu[k] = vehicle.fMin() - f_nom;
    qp.ubu[k] = vehicle.fMax() - f_nom;
    Vec12 x_next;
    integ.step(x, f_nom, kDt, &x_next, &A, &B);
    qp.A[k] = A;
    qp.B[k] = B;
    for (int i = 0; i < 12; ++i) qp.b[k](i) = 1e-3 * n01(rng);  // RTI shift defects
    x = x_next;
  }
  return qp;
}

/// Measured-minus-predicted initial deviations, a slowly drifting sequence.
std::vector<Eigen::VectorXd> initialDeviations(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<Eigen::VectorXd> out;
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(12);
  for (int i = 0; i < count; ++i) {
    for (int j = 0; j < 12; ++j) x0(j) += (j < 9 ? 0.003 : 0.05) * n01(rng);
    out.push_back(x0);
  }
  return out;
}

std::unique_ptr<OcpQpSolver> makeSolver(int id, const OcpQpDims& d) {
  if (id == 0) return std::make_unique<CondensingSolver>(d);
  if (id == 1) {
    CondensingSettings s;
    s.presolve_in_prepare = false;
    return std::make_unique<CondensingSolver>(d, s);
  }
  RiccatiSettings s;
  s.warm_start = id == 3;
  return std::make_unique<RiccatiSolver>(d, s);
}

const char* labelOf(int id) {
  static const std::array<const char*, 4> labels = {"condensing", "condensing_nopresolve",
                                                    "riccati", "riccati_warm"};
  return labels[static_cast<std::size_t>(id)];
}

void report(benchmark::State& state, int id, double iterations, double solves,
            const OcpQpSolution& sol, const OcpQp& qp) {
  int active = 0;
  for (int k = 0; k < qp.dims.N; ++k) {
    active += static_cast<int>(((sol.u[k] - qp.lbu[k]).array() < 1e-7).count() +
                               ((qp.ubu[k] - sol.u[k]).array() < 1e-7).count());
  }
  state.counters["qp_iter"] = iterations / std::max(1.0, solves);
  state.counters["active_bounds"] = active;
  state.counters["relaxed_rows"] = sol.relaxed_rows;
  state.SetLabel(labelOf(id));
}

constexpr int kSteps = 16;  // linearisations along the trajectory, one control step apart

std::vector<OcpQp> rtiSequence(int N) {
  std::vector<OcpQp> qps;
  for (int i = 0; i < kSteps; ++i) qps.push_back(nmpcProblem(N, 1, i));
  return qps;
}

/// x0-independent phase, on the next linearisation of the trajectory each call.
void BM_Prepare(benchmark::State& state) {
  const int id = static_cast<int>(state.range(0)), N = static_cast<int>(state.range(1));
  const std::vector<OcpQp> qps = rtiSequence(N);
  auto solver = makeSolver(id, qps[0].dims);
  OcpQpSolution sol(qps[0].dims);
  const auto x0s = initialDeviations(kSteps, 3);
  for (int i = 0; i < kSteps; ++i) {
    solver->prepare(qps[i]);
    solver->solve(x0s[i], &sol);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    solver->prepare(qps[i++ % kSteps]);
    benchmark::ClobberMemory();
  }
  report(state, id, 0.0, 1.0, sol, qps[kSteps - 1]);
}

/// Feedback phase from scratch: warm start forgotten before every solve.
void BM_SolveCold(benchmark::State& state) {
  const int id = static_cast<int>(state.range(0)), N = static_cast<int>(state.range(1));
  const OcpQp qp = nmpcProblem(N, 1);
  auto solver = makeSolver(id, qp.dims);
  OcpQpSolution sol(qp.dims);
  const auto x0s = initialDeviations(16, 4);
  solver->prepare(qp);
  double iters = 0.0, solves = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    solver->resetWarmStart();
    solver->solve(x0s[i++ % x0s.size()], &sol);
    iters += sol.iterations;
    solves += 1.0;
  }
  report(state, id, iters, solves, sol, qp);
}

/// Feedback phase warm-started from the previous solve, x0 drifting as in closed loop.
void BM_SolveWarm(benchmark::State& state) {
  const int id = static_cast<int>(state.range(0)), N = static_cast<int>(state.range(1));
  const OcpQp qp = nmpcProblem(N, 1);
  auto solver = makeSolver(id, qp.dims);
  OcpQpSolution sol(qp.dims);
  const auto x0s = initialDeviations(16, 4);
  solver->prepare(qp);
  solver->solve(x0s[0], &sol);
  double iters = 0.0, solves = 0.0;
  std::size_t i = 1;
  for (auto _ : state) {
    solver->solve(x0s[i++ % x0s.size()], &sol);
    iters += sol.iterations;
    solves += 1.0;
  }
  report(state, id, iters, solves, sol, qp);
}

/// One RTI step: prepare() on the next linearisation, then solve(): the QP work per step.
/// (The sequence wraps around after kSteps, a jump the warm starts then have to absorb.)
void BM_RtiStep(benchmark::State& state) {
  const int id = static_cast<int>(state.range(0)), N = static_cast<int>(state.range(1));
  const std::vector<OcpQp> qps = rtiSequence(N);
  auto solver = makeSolver(id, qps[0].dims);
  OcpQpSolution sol(qps[0].dims);
  const auto x0s = initialDeviations(kSteps, 5);
  double iters = 0.0, solves = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    solver->prepare(qps[i % kSteps]);
    solver->solve(x0s[i % kSteps], &sol);
    ++i;
    iters += sol.iterations;
    solves += 1.0;
  }
  report(state, id, iters, solves, sol, qps[(i + kSteps - 1) % kSteps]);
}

/// Feedback latency of an RTI step: solve() right after prepare() on the next linearisation.
void BM_RtiFeedback(benchmark::State& state) {
  const int id = static_cast<int>(state.range(0)), N = static_cast<int>(state.range(1));
  const std::vector<OcpQp> qps = rtiSequence(N);
  auto solver = makeSolver(id, qps[0].dims);
  OcpQpSolution sol(qps[0].dims);
  const auto x0s = initialDeviations(kSteps, 5);
  double iters = 0.0, solves = 0.0;
  std::size_t i = 0;
  for (auto _ : state) {
    state.PauseTiming();
    solver->prepare(qps[i % kSteps]);
    state.ResumeTiming();
    solver->solve(x0s[i % kSteps], &sol);
    ++i;
    iters += sol.iterations;
    solves += 1.0;
  }
  report(state, id, iters, solves, sol, qps[(i + kSteps - 1) % kSteps]);
}

void allSizes(benchmark::internal::Benchmark* b) {
  for (int id = 0; id < 4; ++id) {
    for (int N : {5, 10, 20, 40}) b->Args({id, N});
  }
  b->ArgNames({"solver", "N"})->Unit(benchmark::kMicrosecond);
}

}  // namespace

BENCHMARK(BM_Prepare)->Apply(allSizes);
BENCHMARK(BM_SolveCold)->Apply(allSizes);
BENCHMARK(BM_SolveWarm)->Apply(allSizes);
BENCHMARK(BM_RtiStep)->Apply(allSizes);
BENCHMARK(BM_RtiFeedback)->Apply(allSizes);

BENCHMARK_MAIN();
