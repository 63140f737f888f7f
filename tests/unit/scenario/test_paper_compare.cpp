// compare: names checked before anything flies, one column per controller in the given order
// holding that controller's own metrics, and a table that lines them up.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "so3nmpc/scenario/compare.hpp"
#include "so3nmpc/scenario/controller_factory.hpp"

namespace so3nmpc {
namespace {

const Vehicle& firefly() {
  static const Vehicle v(fireflyParams());
  return v;
}

std::string errorOf(const std::string& scenario, const std::vector<std::string>& controllers) {
  CompareSettings s;
  s.controllers = controllers;
  try {
    compareControllers(scenario, firefly(), s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Compare, BadNamesAreRejectedBeforeFlying) {
  EXPECT_NE(errorOf("hoover", {"geometric"}).find("'hoover'"), std::string::npos);
  const std::string unknown = errorOf("hover", {"geometric", "pid"});
  EXPECT_NE(unknown.find("'pid'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("geometric"), std::string::npos) << unknown;  // lists the known ones
  EXPECT_NE(errorOf("hover", {}).find("empty"), std::string::npos);
  EXPECT_NE(errorOf("hover", {"geometric", "geometric"}).find("twice"), std::string::npos);
}

TEST(Compare, OneColumnPerControllerWithItsOwnRun) {
  CompareSettings s;
  s.controllers = {"geometric"};
  s.options.duration_s = 2.0;
  int progress_calls = 0;
  s.progress = [&](const std::string& c, double f) {
    EXPECT_EQ(c, "geometric");
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0 + 1e-9);
    ++progress_calls;
  };
  const CompareResult r = compareControllers("step", firefly(), s);
  EXPECT_EQ(r.scenario, "step");
  ASSERT_EQ(r.columns.size(), 1u);
  const CompareColumn& c = r.columns[0];
  EXPECT_EQ(c.controller, "geometric");
  ASSERT_TRUE(c.run.has_value());
  EXPECT_FALSE(c.sweep.has_value());
  EXPECT_NEAR(c.run->metrics.duration_s, 2.0, 1e-9);
  // The column's numbers are the run's metrics under the contract names.
  EXPECT_DOUBLE_EQ(compareValue(c, "rms_position_error_m"), c.run->metrics.rms_position_error_m);
  EXPECT_DOUBLE_EQ(compareValue(c, "solve_time_us.p99"), c.run->metrics.solve_time_us.p99);
  EXPECT_GT(compareValue(c, "rms_position_error_m"), 0.1);  // a 1 m step is not tracked at once
  EXPECT_TRUE(std::isnan(compareValue(c, "no_such_metric")));
  EXPECT_GT(progress_calls, 5);
}

TEST(Compare, TheTableLinesUpColumnsAndMarksMissingValues) {
  CompareResult r;
  r.scenario = "x";
  CompareColumn a, b;
  a.controller = "first";
  a.metrics = {{"rms_position_error_m", 0.0123}, {"crashed", 0.0}, {"steps", 1001.0}};
  b.controller = "second_controller";
  b.metrics = {{"rms_position_error_m", Metrics::kNaN}, {"extra", 2.5}};
  r.columns = {a, b};
  const std::vector<std::string> names = compareMetricNames(r);
  ASSERT_EQ(names.size(), 4u);
  EXPECT_EQ(names[0], "rms_position_error_m");
  EXPECT_EQ(names[3], "extra");

  const std::string table = formatCompareTable(r);
  std::istringstream in(table);
  std::string header, line;
  std::getline(in, header);
  EXPECT_NE(header.find("first"), std::string::npos);
  EXPECT_LT(header.find("first"), header.find("second_controller"));
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 4u);
  for (const std::string& l : lines) EXPECT_EQ(l.size(), header.size()) << l;  // aligned
  EXPECT_NE(lines[0].find("0.0123"), std::string::npos) << lines[0];
  EXPECT_EQ(lines[0].back(), '-');  // NaN in the second column
  EXPECT_NE(lines[2].find("1001"), std::string::npos);
  EXPECT_EQ(lines[2].find("1001.0"), std::string::npos);  // counts without decimals
  EXPECT_NE(lines[3].find("2.5"), std::string::npos);
}

TEST(Compare, TheSweepIsComparedOnItsSummary) {
  CompareSettings s;
  s.controllers = {"geometric"};
  s.sweep.random_cases = 0;  // the three half-turns
  s.sweep.recovery_window_s = 1.0;
  const CompareResult r = compareControllers("attitude_sweep", firefly(), s);
  ASSERT_EQ(r.columns.size(), 1u);
  ASSERT_TRUE(r.columns[0].sweep.has_value());
  EXPECT_EQ(r.columns[0].sweep->cases.size(), 3u);
  EXPECT_DOUBLE_EQ(compareValue(r.columns[0], "cases"), 3.0);
  EXPECT_DOUBLE_EQ(compareValue(r.columns[0], "success_rate"), r.columns[0].sweep->success_rate);
}

}  // namespace
}  // namespace so3nmpc
