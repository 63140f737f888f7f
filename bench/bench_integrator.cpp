// One shooting interval of the attitude integrator on the hexacopter (n = 6), with and without
// the sensitivities A (12 x 12) and B (12 x 6). Run: build/bench/bench_integrator
#include <benchmark/benchmark.h>

#include <string>

#include "so3nmpc/integrator/attitude_integrator.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/model/attitude_dynamics.hpp"

using namespace so3nmpc;

namespace {

IntegratorSettings settingsFor(int id) {
  switch (id) {
    case 0: return {IntegratorType::kCrouchGrossman3, ExpMethod::kRodrigues, 1};
    case 1: return {IntegratorType::kCrouchGrossman3, ExpMethod::kTruncatedSeries, 1};
    default: return {IntegratorType::kRk4, ExpMethod::kRodrigues, 1};
  }
}

const char* labelFor(int id) {
  switch (id) {
    case 0: return "cg3_rodrigues";
    case 1: return "cg3_truncated";
    default: return "rk4";
  }
}

// Args: integrator id (0 cg3 rodrigues, 1 cg3 truncated, 2 rk4), sensitivities (0/1).
void BM_Step(benchmark::State& state) {
  const Vehicle vehicle(fireflyParams());
  const AttitudeIntegrator integrator(vehicle, settingsFor(static_cast<int>(state.range(0))));
  const bool sens = state.range(1) != 0;
  const Vec12 x = packAttitude(so3::exp(Vec3(0.3, -0.5, 0.8)), Vec3(2.0, -1.0, 0.5));
  RotorVec f(6);
  f << 2.6, 2.4, 2.5, 2.5, 2.7, 2.4;
  Vec12 y;
  Mat12 A;
  Mat12xU B;
  for (auto _ : state) {
    integrator.step(x, f, 0.01, &y, sens ? &A : nullptr, sens ? &B : nullptr);
    benchmark::DoNotOptimize(y);
    benchmark::DoNotOptimize(A);
    benchmark::DoNotOptimize(B);
    benchmark::ClobberMemory();
  }
  state.SetLabel(std::string(labelFor(static_cast<int>(state.range(0)))) +
                 (sens ? " +A,B" : " state only"));
}

}  // namespace

BENCHMARK(BM_Step)->ArgsProduct({{0, 1, 2}, {0, 1}})->ArgNames({"integrator", "sens"});

BENCHMARK_MAIN();
