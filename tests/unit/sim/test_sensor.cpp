// The controller's view of the plant: exact when clean, Gaussian noise with the configured
// spreads (attitude on the group), a delay of whole plant steps, determinism for a seed, and
// no heap use in the loop.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "so3nmpc/lie/so3.hpp"
#include "so3nmpc/sim/plant.hpp"
#include "testing/alloc_counter.hpp"

namespace so3nmpc {
namespace {

PlantState tumbling() {
  PlantState x = hoverState(Vec3(1.0, -2.0, 30.0));
  x.v_W = Vec3(0.5, 0.2, -0.1);
  x.R_WB = so3::exp(Vec3(0.4, -0.2, 1.0));
  x.omega_B = Vec3(0.3, -0.5, 0.8);
  return x;
}

TEST(Sensor, CleanSensorReportsTheTruth) {
  Plant plant(fireflyParams(), PlantSettings{});
  plant.reset(tumbling());
  for (int k = 0; k < 20; ++k) plant.step();
  const StateEstimate e = plant.measure();
  EXPECT_DOUBLE_EQ(e.t_s, plant.time());
  EXPECT_EQ(e.p_W, plant.state().p_W);
  EXPECT_EQ(e.v_W, plant.state().v_W);
  EXPECT_EQ(e.R_WB, plant.state().R_WB);
  EXPECT_EQ(e.omega_B, plant.state().omega_B);
}

struct Spread {
  Vec3 mean = Vec3::Zero();
  Vec3 std = Vec3::Zero();
};

Spread spread(const std::vector<Vec3>& v) {
  Spread s;
  for (const Vec3& x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (const Vec3& x : v) s.std += (x - s.mean).cwiseAbs2();
  s.std = (s.std / static_cast<double>(v.size() - 1)).cwiseSqrt();
  return s;
}

TEST(Sensor, NoiseHasTheConfiguredSpread) {
  PlantSettings s;
  s.sensor.noise = {0.01, 0.02, 0.005, 0.03};
  Plant plant(fireflyParams(), s);
  const PlantState x = tumbling();
  plant.reset(x);
  const int n = 20000;
  std::vector<Vec3> dp, dv, dR, dw;
  for (int k = 0; k < n; ++k) {
    const StateEstimate e = plant.measure();
    dp.push_back(e.p_W - x.p_W);
    dv.push_back(e.v_W - x.v_W);
    dR.push_back(so3::log(x.R_WB.transpose() * e.R_WB));  // n in R exp(n^)
    dw.push_back(e.omega_B - x.omega_B);
    EXPECT_TRUE(so3::isRotation(e.R_WB, 1e-12));
  }
  const std::pair<std::vector<Vec3>*, double> cases[] = {
      {&dp, 0.01}, {&dv, 0.02}, {&dR, 0.005}, {&dw, 0.03}};
  for (const auto& [samples, sigma] : cases) {
    const Spread sp = spread(*samples);
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(std::abs(sp.mean(i)), 4.0 * sigma / std::sqrt(n));
      EXPECT_NEAR(sp.std(i) / sigma, 1.0, 0.03);
    }
  }
  // Axes are independent.
  double cross = 0.0;
  for (const Vec3& d : dp) cross += d.x() * d.y();
  EXPECT_LT(std::abs(cross / n) / (0.01 * 0.01), 0.05);
}

TEST(Sensor, DelayReturnsTheStateFromWholeStepsAgo) {
  PlantSettings s;
  s.dt_s = 1e-3;
  s.sensor.delay_s = 7e-3;
  Plant plant(fireflyParams(), s);
  PlantState x0 = tumbling();
  x0.rotor_thrust_N = RotorVec::Zero(6);
  plant.reset(x0);
  plant.setCommand(RotorVec::Zero(6));  // falling and turning: every step differs
  std::vector<PlantState> truth = {plant.state()};
  // Before 7 steps have passed it reports the initial state, stamped as taken before t = 0.
  EXPECT_NEAR(plant.measure().t_s, -7e-3, 1e-15);
  EXPECT_EQ(plant.measure().p_W, x0.p_W);
  for (int k = 1; k <= 50; ++k) {
    plant.step();
    truth.push_back(plant.state());
    const StateEstimate e = plant.measure();
    const int lag = k - 7;
    if (lag < 0) {
      EXPECT_EQ(e.p_W, x0.p_W);
      continue;
    }
    EXPECT_NEAR(e.t_s, plant.time() - 7e-3, 1e-12);
    EXPECT_EQ(e.p_W, truth[static_cast<std::size_t>(lag)].p_W) << "k = " << k;
    EXPECT_EQ(e.R_WB, truth[static_cast<std::size_t>(lag)].R_WB);
    EXPECT_NE(e.p_W, plant.state().p_W);
  }
}

std::vector<Vec3> measuredPositions(std::uint64_t seed) {
  PlantSettings s;
  s.seed = seed;
  s.sensor.noise = NoiseSettings::typical();
  s.sensor.delay_s = 3e-3;
  Plant plant(fireflyParams(), s);
  plant.reset(tumbling());
  std::vector<Vec3> out;
  for (int k = 0; k < 200; ++k) {
    plant.step();
    out.push_back(plant.measure().p_W);
  }
  return out;
}

TEST(Sensor, SameSeedSameNoiseDifferentSeedDifferentNoise) {
  const auto a = measuredPositions(42), b = measuredPositions(42), c = measuredPositions(43);
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]);
  int differ = 0;
  for (std::size_t k = 0; k < a.size(); ++k) differ += a[k] != c[k];
  EXPECT_EQ(differ, static_cast<int>(a.size()));
}

TEST(Sensor, StepAndMeasureDoNotAllocate) {
  PlantSettings s;
  s.sensor.noise = NoiseSettings::typical();
  s.sensor.delay_s = 5e-3;
  Plant plant(fireflyParams(), s,
              {PlantEvent::impulse(0.01, Vec3::UnitX(), Vec3::Zero(), 0.01),
               PlantEvent::rotorFailure(0.02, 1, 0.3),
               PlantEvent::setAttitude(0.03, so3::exp(Vec3(0.1, 0, 0)), Vec3::Zero())});
  plant.reset(tumbling());
  const RotorVec cmd = RotorVec::Constant(6, 2.0);
  testing::AllocationGuard guard;
  double sink = 0.0;
  for (int k = 0; k < 100; ++k) {
    plant.setCommand(cmd);
    plant.step();
    sink += plant.measure().p_W.x();
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(PlantSetup, BadSettingsAndStatesAreRejectedByName) {
  auto message = [](auto&& make) -> std::string {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  PlantSettings slow;
  slow.dt_s = 2e-3;
  EXPECT_NE(message([&] { Plant p(fireflyParams(), slow); }).find("dt_s"), std::string::npos);
  PlantSettings noisy;
  noisy.sensor.noise.velocity_std_m_s = -1.0;
  EXPECT_NE(message([&] { Plant p(fireflyParams(), noisy); }).find("velocity_std_m_s"),
            std::string::npos);
  PlantSettings late;
  late.sensor.delay_s = std::nan("");
  EXPECT_NE(message([&] { Plant p(fireflyParams(), late); }).find("delay_s"), std::string::npos);
  VehicleParams heavy = fireflyParams();
  heavy.mass_kg = -1.0;
  EXPECT_NE(message([&] { Plant p(heavy, PlantSettings{}); }).find("mass_kg"), std::string::npos);
  Plant plant(fireflyParams(), PlantSettings{});
  PlantState bent = hoverState(Vec3::Zero());
  bent.R_WB(0, 0) = 1.1;
  EXPECT_NE(message([&] { plant.reset(bent); }).find("R_WB"), std::string::npos);
  PlantState three = hoverState(Vec3::Zero());
  three.rotor_thrust_N = RotorVec::Constant(3, 1.0);
  EXPECT_NE(message([&] { plant.reset(three); }).find("rotor_thrust_N"), std::string::npos);
}

}  // namespace
}  // namespace so3nmpc
