// Dense QP solver: cold and warm solves on random QPs of NMPC size and on Maros-Meszaros problems.
//
//   build/bench/bench_dense_qp --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Cold: warm start forgotten and H refactorised every solve. Warm: two neighbouring problems
// (linear term and row bounds shifted, as between control steps) solved alternately, each
// warm-started from the other's active set; "Rti" additionally reuses the Hessian factor.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>
#include <string>

#include "../tests/testing/maros_meszaros.hpp"
#include "so3nmpc/qp/dense_qp_solver.hpp"

namespace {

using so3nmpc::qp::DenseQp;
using so3nmpc::qp::DenseQpSolver;
using so3nmpc::qp::QpStatus;

DenseQp randomQp(int nv, int nc, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto randn = [&](int r, int c) {
    Eigen::MatrixXd M(r, c);
    for (int j = 0; j < c; ++j) {
      for (int i = 0; i < r; ++i) M(i, j) = normal(rng);
    }
    return M;
  };
  DenseQp qp(nv, nc);
  const Eigen::MatrixXd M = randn(nv, nv);
  qp.H = M.transpose() * M / nv + 0.1 * Eigen::MatrixXd::Identity(nv, nv);
  qp.H = 0.5 * (qp.H + qp.H.transpose()).eval();
  qp.g = randn(nv, 1);
  qp.A = randn(nc, nv);
  const Eigen::VectorXd x0 = randn(nv, 1);
  const Eigen::VectorXd v0 = qp.A * x0;
  for (int j = 0; j < nv; ++j) {
    qp.lb[j] = x0[j] - 0.5 - unit(rng);
    qp.ub[j] = x0[j] + 0.5 + unit(rng);
  }
  for (int i = 0; i < nc; ++i) {
    qp.lbA[i] = v0[i] - 0.5 - unit(rng);
    qp.ubA[i] = v0[i] + 0.5 + unit(rng);
  }
  return qp;
}

/// A neighbouring problem: g and the row bounds shifted by `size` (relative, random).
DenseQp neighbour(const DenseQp& qp, double size, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  DenseQp next = qp;
  for (int j = 0; j < qp.nv(); ++j) next.g[j] += size * normal(rng);
  for (int i = 0; i < qp.nc(); ++i) {
    const double shift = size * normal(rng);
    next.lbA[i] += shift;
    next.ubA[i] += shift;
  }
  return next;
}

void report(benchmark::State& state, const DenseQpSolver& s, long iterations, long solves) {
  if (s.status() != QpStatus::kSolved) state.SkipWithError(s.message());
  state.counters["active_set_changes"] = static_cast<double>(iterations) / static_cast<double>(solves);
  state.counters["active"] = s.activeSetSize();
  state.counters["prox_iters"] = s.proxIterations();
}

void runCold(benchmark::State& state, const DenseQp& qp) {
  DenseQpSolver s(qp.nv(), qp.nc());
  long iterations = 0;
  long solves = 0;
  for (auto _ : state) {
    s.resetWarmStart();
    benchmark::DoNotOptimize(s.solve(qp));
    iterations += s.iterations();
    ++solves;
  }
  report(state, s, iterations, solves);
}

void runWarm(benchmark::State& state, const DenseQp& qp, bool hessian_unchanged) {
  const DenseQp other = neighbour(qp, 1e-2, 99);
  DenseQpSolver s(qp.nv(), qp.nc());
  s.solve(qp);
  long iterations = 0;
  long solves = 0;
  bool flip = false;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.solve(flip ? qp : other, hessian_unchanged));
    flip = !flip;
    iterations += s.iterations();
    ++solves;
  }
  report(state, s, iterations, solves);
}

void BM_RandomCold(benchmark::State& state) {
  runCold(state, randomQp(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 1));
}
void BM_RandomWarm(benchmark::State& state) {
  runWarm(state, randomQp(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 1), false);
}
void BM_RandomWarmRti(benchmark::State& state) {
  runWarm(state, randomQp(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 1), true);
}
BENCHMARK(BM_RandomCold)->Args({60, 100})->Args({120, 200})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RandomWarm)->Args({60, 100})->Args({120, 200})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RandomWarmRti)->Args({60, 100})->Args({120, 200})->Unit(benchmark::kMicrosecond);

const char* const kMarosMeszaros[] = {"HS118", "QAFIRO", "DUAL1", "CVXQP1_S"};

void BM_MarosMeszarosCold(benchmark::State& state) {
  const std::string name = kMarosMeszaros[state.range(0)];
  const std::string file = std::string(SO3NMPC_SHARED_DATA_DIR) + "/qp/maros_meszaros/" + name + ".qp.txt";
  state.SetLabel(name);
  if (!std::filesystem::exists(file)) {
    state.SkipWithError(("shared data absent: " + file).c_str());
    return;
  }
  runCold(state, so3nmpc::testing::toDenseQp(so3nmpc::testing::loadMarosMeszaros(file)));
}
void BM_MarosMeszarosWarm(benchmark::State& state) {
  const std::string name = kMarosMeszaros[state.range(0)];
  const std::string file = std::string(SO3NMPC_SHARED_DATA_DIR) + "/qp/maros_meszaros/" + name + ".qp.txt";
  state.SetLabel(name);
  if (!std::filesystem::exists(file)) {
    state.SkipWithError(("shared data absent: " + file).c_str());
    return;
  }
  runWarm(state, so3nmpc::testing::toDenseQp(so3nmpc::testing::loadMarosMeszaros(file)), true);
}
BENCHMARK(BM_MarosMeszarosCold)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MarosMeszarosWarm)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
