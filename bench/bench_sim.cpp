// Speed of the simulator and the geometric baseline: plant steps per second (clean and with
// noise, delay and events), one geometric controller update, the allocation (exact and
// saturated), and a whole closed-loop second of hover.
#include <benchmark/benchmark.h>

#include "so3nmpc/control/geometric_controller.hpp"
#include "so3nmpc/control/wrench_allocation.hpp"
#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/registry.hpp"
#include "so3nmpc/scenario/runner.hpp"
#include "so3nmpc/sim/plant.hpp"

namespace so3nmpc {
namespace {

PlantState moving() {
  PlantState x = hoverState(Vec3(0, 0, 5));
  x.v_W = Vec3(1.0, -0.5, 0.2);
  x.R_WB = so3::exp(Vec3(0.2, -0.1, 0.3));
  x.omega_B = Vec3(0.5, -0.4, 0.2);
  return x;
}

void BM_PlantStep(benchmark::State& state) {
  Plant plant(fireflyParams(), PlantSettings{});
  plant.reset(moving());
  plant.setCommand(RotorVec::Constant(6, 2.6));
  for (auto _ : state) {
    plant.step();
    benchmark::DoNotOptimize(plant.state().p_W.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlantStep);

void BM_PlantStepNoisyDelayedWithEvents(benchmark::State& state) {
  PlantSettings s;
  s.sensor.noise = NoiseSettings::typical();
  s.sensor.delay_s = 5e-3;
  s.aero.linear_drag_N_s_m = Vec3(0.1, 0.1, 0.2);
  Plant plant(fireflyParams(), s,
              {PlantEvent::impulse(1e9, Vec3::UnitX(), Vec3::Zero(), 1.0),
               PlantEvent::rotorFailure(1e9, 0)});
  plant.reset(moving());
  plant.setCommand(RotorVec::Constant(6, 2.6));
  for (auto _ : state) {
    plant.step();
    benchmark::DoNotOptimize(plant.measure().p_W.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PlantStepNoisyDelayedWithEvents);

void BM_GeometricUpdate(benchmark::State& state) {
  const Vehicle v(fireflyParams());
  auto c = makeGeometricController(v);
  StateEstimate x;
  x.p_W = Vec3(0.1, -0.2, 0.9);
  x.v_W = Vec3(0.3, 0.1, 0.0);
  x.R_WB = so3::exp(Vec3(0.05, -0.03, 0.2));
  x.omega_B = Vec3(0.2, -0.1, 0.05);
  FlatReference ref;
  ref.p_W = Vec3(0, 0, 1);
  ref.a_W = Vec3(0.2, 0, 0);
  ref.j_W = Vec3(0.1, 0.1, 0);
  for (auto _ : state) benchmark::DoNotOptimize(c->update(x, ref).thrust_N.data());
}
BENCHMARK(BM_GeometricUpdate);

void BM_AllocationExact(benchmark::State& state) {
  const Vehicle v(fireflyParams());
  WrenchAllocator a(v);
  const Vec4 w(16.0, 0.3, -0.2, 0.05);
  for (auto _ : state) benchmark::DoNotOptimize(a.allocate(w).data());
}
BENCHMARK(BM_AllocationExact);

void BM_AllocationSaturated(benchmark::State& state) {
  const Vehicle v(fireflyParams());
  WrenchAllocator a(v);
  const Vec4 w(15.1, 1.5, -0.8, 2.0);
  for (auto _ : state) benchmark::DoNotOptimize(a.allocate(w).data());
  state.counters["iterations"] = a.lastIterations();
}
BENCHMARK(BM_AllocationSaturated);

void BM_ClosedLoopHoverOneSecond(benchmark::State& state) {
  const Vehicle v(fireflyParams());
  ScenarioOptions o;
  o.duration_s = 1.0;
  const Scenario s = makeScenario("hover", o);
  auto c = makeController("geometric", v);
  for (auto _ : state) benchmark::DoNotOptimize(runScenario(s, v, *c).log.rows.data());
  state.counters["plant_steps_per_s"] =
      benchmark::Counter(1000.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopHoverOneSecond)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace so3nmpc

BENCHMARK_MAIN();
