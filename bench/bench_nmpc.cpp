// The RTI step, phase by phase: prepare(), feedback() and their sum (total) of the RtiSolver
// timed in a closed loop on the prediction model (one shooting interval per step), for N = 5,
// 10, 20, 40 intervals over the 50 ms horizon, both QP solvers, at hover (small random rate
// disturbances) and during a 90 deg manoeuvre (restarted every 0.5 s). Every call is timed in
// thread CPU time (CLOCK_THREAD_CPUTIME_ID: preemption by other processes is not counted): the
// counters p50_us (median), p99_us and max_us are per-call statistics; the mean is Google
// Benchmark's time. `so3nmpc bench` prints the same statistics as a table.
// BM_ControllerUpdate times the whole NmpcAttitudeController::update() (feedback, references,
// governor, prepare) through repeated recoveries from 180 deg. BM_RecoveryLawChoose times the
// recovery law's one-off choice by rollouts, BM_RecoveryLawCommand one of its commands.
//
//   build/bench/bench_nmpc --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <time.h>

#include <algorithm>
#include <random>
#include <vector>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"
#include "so3nmpc/nmpc/nmpc_attitude_controller.hpp"
#include "so3nmpc/nmpc/rti_solver.hpp"

using namespace so3nmpc;

namespace {

const char* const kSolvers[] = {"condensing", "riccati"};
double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

const char* const kPhases[] = {"prepare ", "feedback ", "total "};

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

void report(benchmark::State& state, std::vector<double>* samples) {
  if (samples->empty()) return;
  std::sort(samples->begin(), samples->end());
  const auto at = [&](double q) {
    const std::size_t i = static_cast<std::size_t>(q * static_cast<double>(samples->size() - 1));
    return (*samples)[i] * 1e6;
  };
  state.counters["p50_us"] = at(0.5);
  state.counters["p99_us"] = at(0.99);
  state.counters["max_us"] = samples->back() * 1e6;
}

/// Args: N, solver (0 condensing, 1 riccati), scenario (0 hover, 1 manoeuvre), phase (0 prepare,
/// 1 feedback, 2 total), state space (0 euclidean, 1 tangent).
void BM_RtiPhase(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  ocp::OcpSettings os;
  os.num_intervals = N;
  os.state_space =
      state.range(4) == 0 ? ocp::StateSpaceKind::kEuclidean : ocp::StateSpaceKind::kTangent;
  const ocp::AttitudeOcp ocp(firefly(), os);
  nmpc::RtiSettings rs;
  rs.qp_solver = kSolvers[state.range(1)];
  nmpc::RtiSolver solver(ocp, rs);
  const ocp::NodeParams p = ocp.hoverParams(firefly().mass() * kGravity);
  for (int k = 0; k <= N; ++k) solver.setNodeParams(k, p);
  const bool manoeuvre = state.range(2) == 1;
  const int phase = static_cast<int>(state.range(3));
  const Vec12 start =
      packAttitude(manoeuvre ? so3::exp(Vec3(M_PI / 2, 0.0, 0.0)) : Mat3::Identity(), Vec3::Zero());
  const int cycle = static_cast<int>(0.5 / ocp.dt());
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.02);  // rad/s per step
  Vec12 x = start;
  RotorVec u;
  solver.initialize(x);
  int step = 0;
  std::vector<double> samples;
  samples.reserve(static_cast<std::size_t>(state.max_iterations));
  for (auto _ : state) {
    if (step == cycle) {
      x = start;
      solver.initialize(x);
      step = 0;
    }
    const double t0 = threadCpuSeconds();
    solver.prepare();
    const double t1 = threadCpuSeconds();
    solver.feedback(x, &u);
    const double t2 = threadCpuSeconds();
    ocp.dynamics(x, u, &x);
    if (!manoeuvre) x.tail<3>() += Vec3(noise(rng), noise(rng), noise(rng));
    ++step;
    const double d = phase == 0 ? t1 - t0 : phase == 1 ? t2 - t1 : t2 - t0;
    state.SetIterationTime(d);
    samples.push_back(d);
  }
  report(state, &samples);
  state.SetLabel(std::string(kPhases[phase]) + kSolvers[state.range(1)] +
                 (manoeuvre ? " manoeuvre90" : " hover") +
                 (state.range(4) == 0 ? " euclidean" : " tangent"));
}

void rtiArgs(benchmark::internal::Benchmark* b) {
  for (int N : {5, 10, 20, 40}) {
    for (int solver : {0, 1}) {
      for (int scenario : {0, 1}) {
        for (int phase : {0, 1, 2}) b->Args({N, solver, scenario, phase, 0});
      }
    }
  }
  for (int solver : {0, 1}) {
    for (int phase : {0, 1}) b->Args({10, solver, 1, phase, 1});
  }
}

BENCHMARK(BM_RtiPhase)
    ->Apply(rtiArgs)
    ->UseManualTime()
    ->Iterations(1000)
    ->Unit(benchmark::kMicrosecond);

/// Times every update() of `c` through repeated recoveries (200 steps each) from `start` on the
/// prediction model; returns how many commands were the recovery law's.
int timeRecoveries(benchmark::State& state, nmpc::NmpcAttitudeController& c, const Vec12& start) {
  AttitudeTarget target;
  target.thrust_N = firefly().mass() * kGravity;
  Vec12 x = start;
  int step = 0, law_steps = 0;
  std::vector<double> samples;
  samples.reserve(static_cast<std::size_t>(state.max_iterations));
  for (auto _ : state) {
    if (step == 200) {  // 1 s per recovery
      x = start;
      c.reset();
      step = 0;
    }
    StateEstimate e;
    e.R_WB = attitudeOf(x);
    e.omega_B = rateOf(x);
    const double t0 = threadCpuSeconds();
    const RotorCommand cmd = c.update(e, target);
    const double d = threadCpuSeconds() - t0;
    c.ocp().dynamics(x, cmd.thrust_N, &x);
    law_steps += cmd.recovery_law ? 1 : 0;
    ++step;
    state.SetIterationTime(d);
    samples.push_back(d);
  }
  report(state, &samples);
  return law_steps;
}

/// The whole controller step during recoveries from 180 deg (governor engaged, then released).
void BM_ControllerUpdate(benchmark::State& state) {
  nmpc::NmpcControllerSettings s;
  s.rti.qp_solver = kSolvers[state.range(0)];
  nmpc::NmpcAttitudeController c(firefly(), s);
  timeRecoveries(state, c, packAttitude(so3::exp(Vec3(M_PI, 0.0, 0.0)), Vec3::Zero()));
  state.SetLabel(std::string("update ") + kSolvers[state.range(0)] + " recovery180");
}

BENCHMARK(BM_ControllerUpdate)
    ->Arg(0)
    ->Arg(1)
    ->UseManualTime()
    ->Iterations(1000)
    ->Unit(benchmark::kMicrosecond);

/// The whole controller step through repeated recoveries from sweep case 206's start (104 deg,
/// spinning at 3.7 rad/s): the spin target, the recovery law's choice spread over six steps
/// (six rollouts each and the best so far again, which flies meanwhile), its commands, then the
/// NMPC again.
void BM_ControllerUpdateRecoveryLaw(benchmark::State& state) {
  nmpc::NmpcAttitudeController c(firefly());
  const Mat3 R0 = Eigen::Quaterniond(0.275307663, 0.7756731616, -0.1412942725, -0.5500661466)
                      .normalized()
                      .toRotationMatrix();
  state.counters["law_steps"] = timeRecoveries(state, c, packAttitude(R0, Vec3(-9.204, 11.176, -3.714)));
  state.SetLabel("update condensing recovery-law spin (case 206)");
}
BENCHMARK(BM_ControllerUpdateRecoveryLaw)
    ->UseManualTime()
    ->Iterations(1000)
    ->Unit(benchmark::kMicrosecond);

/// The recovery law's whole choice (nmpc/recovery_law.hpp) in one call, as RecoveryLaw::choose
/// makes it (the controller spreads it over six steps): the 32 rollouts of up to 2 s from sweep
/// case 206's start (104 deg, (-9.2, 11.2, -3.7) rad/s), each stopped once
/// it loses more than the best so far or than the trusted 4.5 m; and one command of the law.
void BM_RecoveryLawChoose(benchmark::State& state) {
  nmpc::RecoveryLaw law(firefly(), {});
  const Mat3 R = Eigen::Quaterniond(0.275307663, 0.7756731616, -0.1412942725, -0.5500661466)
                     .normalized()
                     .toRotationMatrix();
  const Vec3 w(-9.204, 11.176, -3.714);
  const RotorVec f = RotorVec::Constant(firefly().rotorCount(), firefly().hoverThrustPerRotor());
  std::vector<double> samples;
  samples.reserve(static_cast<std::size_t>(state.max_iterations));
  for (auto _ : state) {
    const double t0 = threadCpuSeconds();
    const nmpc::RecoveryPrediction p = law.choose(R, w, 0.0, f, 4.5);
    const double d = threadCpuSeconds() - t0;
    benchmark::DoNotOptimize(p);
    state.SetIterationTime(d);
    samples.push_back(d);
  }
  report(state, &samples);
  state.SetLabel("recovery law: choose (32 rollouts)");
}
BENCHMARK(BM_RecoveryLawChoose)->UseManualTime()->Iterations(200)->Unit(benchmark::kMicrosecond);

void BM_RecoveryLawCommand(benchmark::State& state) {
  nmpc::RecoveryLaw law(firefly(), {});
  const Mat3 R = so3::exp(Vec3(2.0, 0.5, 0.1));
  const Vec3 w(-9.204, 11.176, -3.714);
  int l = 0;
  for (auto _ : state) {
    bool long_way = true;
    benchmark::DoNotOptimize(law.command(l, R, w, -1.0, &long_way));
    l = (l + 1) % law.familySize();
  }
  state.SetLabel("recovery law: one command");
}
BENCHMARK(BM_RecoveryLawCommand)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
