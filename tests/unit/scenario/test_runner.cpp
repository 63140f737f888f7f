// The closed loop: controller at its own rate with zero-order hold, every command checked
// and bad ones recorded (and kept away from the rotors), compute time measured, delay and
// noise passed through, determinism for a seed, crash handling.
#include <gtest/gtest.h>

#include <time.h>

#include <cmath>
#include <vector>

#include "so3nmpc/control/geometric_controller.hpp"
#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/registry.hpp"
#include "so3nmpc/scenario/runner.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc {
namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

/// Sends a fixed thrust set and records what it was shown.
class Recorder final : public Controller {
 public:
  explicit Recorder(RotorVec f) : f_(std::move(f)) {}
  std::string name() const override { return "recorder"; }
  RotorCommand update(const StateEstimate& x, const FlatReference& ref) override {
    seen_t.push_back(x.t_s);
    seen_p.push_back(x.p_W);
    refs.push_back(ref.p_W);
    RotorCommand c;
    c.thrust_N = f_;
    return c;
  }
  void reset() override { ++resets; }
  std::vector<double> seen_t;
  std::vector<Vec3> seen_p, refs;
  int resets = 0;
  RotorVec f_;
};

Scenario shortHover(double duration = 0.5) {
  ScenarioOptions o;
  o.duration_s = duration;
  return makeScenario("hover", o);
}

TEST(Runner, ControllerRunsAtItsRateOnTheEstimate) {
  Recorder c(RotorVec::Constant(6, firefly().hoverThrustPerRotor()));
  const Scenario s = shortHover(0.5);
  const RunResult r = runScenario(s, firefly(), c, {});
  ASSERT_EQ(c.seen_t.size(), 101u);  // t = 0, 5 ms, ..., 500 ms
  ASSERT_EQ(r.log.rows.size(), 101u);
  for (std::size_t k = 0; k < c.seen_t.size(); ++k) {
    EXPECT_NEAR(c.seen_t[k], 0.005 * static_cast<double>(k), 1e-12);
    EXPECT_NEAR(r.log.rows[k].t_s, 0.005 * static_cast<double>(k), 1e-12);
  }
  EXPECT_EQ(c.resets, 1);
  EXPECT_EQ(r.plant_steps, 500);
  EXPECT_EQ(r.scenario, "hover");
  EXPECT_EQ(r.controller, "recorder");
  EXPECT_EQ(r.metrics.command_violations, 0);
  // Exact hover thrust from an exact hover: nothing moves.
  EXPECT_LT(r.metrics.max_position_error_m, 1e-12);
}

TEST(Runner, CommandIsHeldBetweenUpdates) {
  // A controller that alternates two thrust levels every update: the rotors see a square
  // wave of the controller's period, with the motor lag in between.
  class Alternating final : public Controller {
   public:
    std::string name() const override { return "alternating"; }
    RotorCommand update(const StateEstimate&, const FlatReference&) override {
      RotorCommand c;
      c.thrust_N = RotorVec::Constant(6, (k_++ % 2) ? 3.0 : 2.0);
      return c;
    }
    int k_ = 0;
  } c;
  Scenario s = shortHover(0.1);
  s.plant.motor_dynamics = false;
  const RunResult r = runScenario(s, firefly(), c, {});
  // The delivered thrust logged at update k is what update k-1 asked for (held 5 ms).
  for (std::size_t k = 1; k < r.log.rows.size(); ++k) {
    EXPECT_DOUBLE_EQ(r.log.rows[k].thrust_N(0), r.log.rows[k - 1].thrust_cmd_N(0));
  }
}

TEST(Runner, NonFiniteCommandsAreCaughtAndNeverReachTheRotors) {
  RotorVec bad = RotorVec::Constant(6, firefly().hoverThrustPerRotor());
  bad(2) = std::nan("");
  Recorder c(bad);
  const RunResult r = runScenario(shortHover(0.2), firefly(), c, {});
  EXPECT_EQ(r.metrics.command_violations, static_cast<int>(r.log.rows.size()));
  for (const LogRow& row : r.log.rows) {
    EXPECT_FALSE(row.command_valid);
    EXPECT_TRUE(row.thrust_N.allFinite());  // rotor 2 kept its previous (hover) command
  }
  EXPECT_FALSE(r.metrics.crashed);
  EXPECT_LT(r.metrics.max_position_error_m, 1e-9);
}

TEST(Runner, OutOfBoundsAndWrongSizeCommandsAreViolations) {
  Recorder over(RotorVec::Constant(6, 6.2));
  EXPECT_GT(runScenario(shortHover(0.05), firefly(), over, {}).metrics.command_violations, 0);
  Recorder under(RotorVec::Constant(6, -0.1));
  EXPECT_GT(runScenario(shortHover(0.05), firefly(), under, {}).metrics.command_violations, 0);
  Recorder four(RotorVec::Constant(4, 2.0));
  const RunResult r = runScenario(shortHover(0.05), firefly(), four, {});
  EXPECT_EQ(r.metrics.command_violations, static_cast<int>(r.log.rows.size()));
  Recorder fine(RotorVec::Constant(6, 6.13));
  EXPECT_EQ(runScenario(shortHover(0.05), firefly(), fine, {}).metrics.command_violations, 0);
  RotorCommand c;
  c.thrust_N = RotorVec::Constant(6, 0.0);
  EXPECT_TRUE(commandValid(c, firefly()));
  c.thrust_N(5) = INFINITY;
  EXPECT_FALSE(commandValid(c, firefly()));
}

TEST(Runner, ComputeTimeIsMeasured) {
  class Slow final : public Controller {
   public:
    std::string name() const override { return "slow"; }
    RotorCommand update(const StateEstimate&, const FlatReference&) override {
      // Spin for 200 us of this thread's CPU time, the clock the runner measures with: spinning
      // on the wall clock counts less whenever the scheduler preempts the thread (seen in CI).
      const auto cpu_us = [] {
        timespec t{};
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
        return t.tv_sec * 1e6 + t.tv_nsec * 1e-3;
      };
      const double until = cpu_us() + 200.0;
      while (cpu_us() < until) {
      }
      RotorCommand c;
      c.thrust_N = RotorVec::Constant(6, 2.5);
      return c;
    }
  } c;
  const RunResult r = runScenario(shortHover(0.05), firefly(), c, {});
  EXPECT_GE(r.metrics.solve_time_us.median, 200.0);
  EXPECT_GE(r.log.rows[3].compute_time_us, 200.0);
}

TEST(Runner, DelayAndNoiseReachTheController) {
  ScenarioOptions o;
  o.duration_s = 0.2;
  o.delay_s = 0.01;
  o.noise = true;
  const Scenario s = makeScenario("hover", o);
  Recorder c(RotorVec::Constant(6, firefly().hoverThrustPerRotor()));
  runScenario(s, firefly(), c, {});
  EXPECT_NEAR(c.seen_t[10], 0.05 - 0.01, 1e-12);
  double spread = 0.0;
  for (const Vec3& p : c.seen_p) spread = std::max(spread, (p - Vec3(0, 0, 1)).norm());
  EXPECT_GT(spread, 1e-3);  // noisy, although the vehicle does not move
}

std::vector<double> noisyRun(std::uint64_t seed) {
  ScenarioOptions o;
  o.duration_s = 1.0;
  o.noise = true;
  o.seed = seed;
  auto c = makeController("geometric", firefly());
  const RunResult r = runScenario(makeScenario("step", o), firefly(), *c, {});
  std::vector<double> x;
  for (const LogRow& row : r.log.rows) x.push_back(row.p_W.x() + row.thrust_N.sum());
  return x;
}

TEST(Runner, DeterministicForASeed) {
  const auto a = noisyRun(5), b = noisyRun(5), c = noisyRun(6);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]);
  EXPECT_NE(a.back(), c.back());
}

TEST(Runner, CrashEndsTheRun) {
  Recorder off(RotorVec::Zero(6));  // motors off at 1 m: on the ground in about 0.45 s
  const RunResult r = runScenario(shortHover(3.0), firefly(), off, {});
  EXPECT_TRUE(r.metrics.crashed);
  EXPECT_TRUE(r.stopped_early);
  EXPECT_LT(r.log.rows.back().p_W.z(), 0.0);
  EXPECT_LT(r.log.rows.back().t_s, 0.6);
  RunOptions keep_going;
  keep_going.stop_on_crash = false;
  Recorder off2(RotorVec::Zero(6));
  const RunResult r2 = runScenario(shortHover(1.0), firefly(), off2, keep_going);
  EXPECT_TRUE(r2.metrics.crashed);
  EXPECT_FALSE(r2.stopped_early);
  EXPECT_EQ(r2.log.rows.size(), 201u);
}

TEST(Runner, ProgressIsReported) {
  Recorder c(RotorVec::Constant(6, firefly().hoverThrustPerRotor()));
  RunOptions o;
  std::vector<double> ticks;
  o.progress = [&](double t, double d) {
    ticks.push_back(t);
    EXPECT_DOUBLE_EQ(d, 1.0);
  };
  o.progress_period_s = 0.25;
  runScenario(shortHover(1.0), firefly(), c, o);
  ASSERT_GE(ticks.size(), 4u);
  EXPECT_LE(ticks.size(), 6u);
  EXPECT_NEAR(ticks.back(), 1.0, 0.26);
}

TEST(Runner, HeapUseDoesNotGrowWithTheRunLength) {
  // Everything is sized before the loop: a run three times longer allocates exactly as often.
  auto count = [](double duration) {
    ScenarioOptions o;
    o.duration_s = duration;
    o.noise = true;
    o.delay_s = 0.004;
    const Scenario s = makeScenario("step", o);
    auto c = makeController("geometric", firefly());
    testing::AllocationGuard guard;
    const RunResult r = runScenario(s, firefly(), *c, {});
    EXPECT_GT(r.log.rows.size(), 100u);
    return guard.count();
  };
  const std::size_t short_run = count(1.0), long_run = count(3.0);
  EXPECT_EQ(short_run, long_run);
}

TEST(Runner, RejectsScenariosItCannotRun) {
  Recorder c(RotorVec::Constant(6, 2.5));
  Scenario s = shortHover();
  s.controller_rate_hz = 300.0;
  EXPECT_THROW(runScenario(s, firefly(), c, {}), std::invalid_argument);
  Scenario q = shortHover();
  VehicleParams quad = fireflyParams();
  quad.rotors.resize(4);
  q.plant_vehicle = quad;
  EXPECT_THROW(runScenario(q, firefly(), c, {}), std::invalid_argument);
}

TEST(Runner, TruthVehicleCanDifferFromTheModel) {
  // The plant is 10 % heavier than the controller thinks: the Lee law (no integrator) hovers
  // lower by dm g / (m_model k_x): m_model (g + k_x e) = m_true g.
  Scenario s = makeScenario("hover");
  VehicleParams heavy = fireflyParams();
  heavy.mass_kg *= 1.1;
  s.plant_vehicle = heavy;
  auto c = makeController("geometric", firefly());
  const RunResult r = runScenario(s, firefly(), *c, {});
  const double expected_sag = 0.1 * kGravity / LeePositionGains{}.k_position_1_s2.z();
  EXPECT_NEAR(1.0 - r.log.rows.back().p_W.z(), expected_sag, 0.01 * expected_sag);
  EXPECT_EQ(r.vehicle, "asctec_firefly");
}

}  // namespace
}  // namespace so3nmpc
