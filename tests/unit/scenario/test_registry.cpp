// Scenario and controller registries: names, descriptions, errors that list the known names,
// the common options.
#include <gtest/gtest.h>

#include <algorithm>

#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/registry.hpp"

namespace so3nmpc {
namespace {

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(ScenarioRegistry, EveryEntryBuildsAValidScenarioOfItsName) {
  const std::vector<std::string> names = scenarioNames();
  EXPECT_TRUE(contains(names, "hover"));
  EXPECT_TRUE(contains(names, "step"));
  for (const ScenarioEntry& e : scenarioRegistry()) {
    const Scenario s = makeScenario(e.name);
    EXPECT_EQ(s.name, e.name);
    EXPECT_FALSE(e.description.empty());
    EXPECT_EQ(validate(s), "") << e.name;
    EXPECT_TRUE(s.make_reference() != nullptr);
  }
}

TEST(ScenarioRegistry, UnknownNameListsTheKnownOnes) {
  try {
    makeScenario("hoover");
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'hoover'"), std::string::npos) << m;
    for (const std::string& n : scenarioNames()) EXPECT_NE(m.find(n), std::string::npos) << m;
  }
}

TEST(ScenarioRegistry, HoverAndStepAreWhatTheySay) {
  const Scenario h = makeScenario("hover");
  EXPECT_EQ(h.initial_state.p_W, Vec3(0, 0, 1));
  const StateEstimate x;
  auto href = h.make_reference();
  const FlatReference r0 = href->sample(0.0, x), r9 = href->sample(9.0, x);
  EXPECT_TRUE(r0.p_W == Vec3(0, 0, 1) && r9.p_W == Vec3(0, 0, 1));
  EXPECT_DOUBLE_EQ(h.controller_rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(h.plant.dt_s, 1e-3);

  const Scenario s = makeScenario("step");
  EXPECT_DOUBLE_EQ(s.duration_s, 6.0);
  auto sref = s.make_reference();
  const FlatReference before = sref->sample(0.99, x), after = sref->sample(1.0, x);
  EXPECT_TRUE(before.p_W == Vec3(0, 0, 1));
  EXPECT_TRUE(after.p_W == Vec3(1, 0, 1));
  ASSERT_TRUE(s.metrics.step.has_value());
  EXPECT_DOUBLE_EQ(s.metrics.step->t_s, 1.0);
}

TEST(ScenarioRegistry, CommonOptionsAreApplied) {
  ScenarioOptions o;
  o.duration_s = 2.5;
  o.seed = 99;
  o.noise = true;
  o.delay_s = 0.005;
  const Scenario s = makeScenario("step", o);
  EXPECT_DOUBLE_EQ(s.duration_s, 2.5);
  EXPECT_EQ(s.plant.seed, 99u);
  EXPECT_DOUBLE_EQ(s.plant.sensor.delay_s, 0.005);
  EXPECT_DOUBLE_EQ(s.plant.sensor.noise.position_std_m, NoiseSettings::typical().position_std_m);
  ScenarioOptions bad;
  bad.duration_s = -1.0;
  try {
    makeScenario("hover", bad);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("duration"), std::string::npos);
  }
  ScenarioOptions late;
  late.delay_s = 5.0;
  EXPECT_THROW(makeScenario("hover", late), std::invalid_argument);
}

TEST(ScenarioValidate, RatesMustDivide) {
  Scenario s = makeScenario("hover");
  s.controller_rate_hz = 300.0;  // 3.33 plant steps
  EXPECT_NE(validate(s).find("controller period"), std::string::npos);
  s.controller_rate_hz = 2000.0;  // faster than the plant
  EXPECT_NE(validate(s), "");
  s.controller_rate_hz = 500.0;
  EXPECT_EQ(validate(s), "");
}

TEST(ControllerRegistry, GeometricAndUnknown) {
  EXPECT_TRUE(contains(controllerNames(), "geometric"));
  const Vehicle v(fireflyParams());
  for (const ControllerEntry& e : controllerRegistry()) {
    auto c = makeController(e.name, v);
    ASSERT_TRUE(c != nullptr);
    EXPECT_EQ(c->name(), e.name);
    EXPECT_FALSE(e.description.empty());
  }
  try {
    makeController("pid", v);
    FAIL();
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'pid'"), std::string::npos);
    EXPECT_NE(m.find("geometric"), std::string::npos);
  }
}

}  // namespace
}  // namespace so3nmpc
