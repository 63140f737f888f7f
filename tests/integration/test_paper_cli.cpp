// The CLI for the paper's experiments: `compare` prints the side-by-side table and writes
// compare.json / compare.csv and each controller's files; `sweep` (and `run attitude_sweep`)
// write metrics.json with success_rate and sweep.csv; bad names exit 2 naming them.
#include <gtest/gtest.h>

#include "testing/cli_fixture.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using so3nmpc::testing::countLines;
using so3nmpc::testing::slurp;
using Result = so3nmpc::testing::CliResult;

class PaperCli : public so3nmpc::testing::CliTest {};

TEST_F(PaperCli, ListShowsThePaperScenarios) {
  const Result r = run("list");
  ASSERT_EQ(r.code, 0);
  for (const char* name :
       {"flip_recovery", "spiral", "square", "square_rotor_failure", "attitude_sweep"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
}

TEST_F(PaperCli, CompareWritesTheTableJsonCsvAndEachRun) {
  const fs::path out = dir_ / "cmp";
  const Result r =
      run("compare square_rotor_failure --controllers geometric --duration 6 --out " +
          out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  // The table: a header with the controller, one line per metric.
  EXPECT_NE(r.out.find("geometric"), std::string::npos) << r.out;
  for (const char* m : {"altitude_loss_m", "recovery_time_s", "rms_position_error_m",
                        "max_position_error_m", "rms_heading_error_rad", "crashed",
                        "solve_time_us.median", "solve_time_us.p99", "solve_time_us.max",
                        "qp_iterations.median", "qp_iterations.max", "relaxed_steps",
                        "thrust_saturated_fraction", "detected_rotor", "detection_time_s"}) {
    EXPECT_NE(r.out.find(m), std::string::npos) << m;
  }
  const std::string json = slurp(out / "compare.json");
  EXPECT_NE(json.find("\"scenario\": \"square_rotor_failure\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"controllers\": ["), std::string::npos);
  EXPECT_NE(json.find("\"rms_position_error_m\""), std::string::npos);
  EXPECT_NE(json.find("\"detected_rotor\": 0"), std::string::npos);
  const std::string csv = slurp(out / "compare.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "metric,geometric");
  EXPECT_NE(csv.find("\nrms_position_error_m,"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "geometric" / "log.csv"));
  EXPECT_TRUE(fs::exists(out / "geometric" / "metrics.json"));
  // 6 s at 200 Hz plus the final state.
  EXPECT_EQ(countLines(slurp(out / "geometric" / "log.csv")), 1 + 1201);
}

TEST_F(PaperCli, CompareRejectsAnUnknownControllerByName) {
  const Result r = run("compare hover --controllers geometric,bogus --out " +
                       (dir_ / "x").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("'bogus'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "x" / "compare.json"));
  EXPECT_EQ(run("compare nowhere --controllers geometric").code, 2);
}

TEST_F(PaperCli, SweepWritesSuccessRateAndOneRowPerCase) {
  const fs::path out = dir_ / "sweep";
  const Result r = run("sweep --controller geometric --count 4 --window 1 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("success_rate"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("7/7 cases"), std::string::npos) << r.err;  // the progress bar
  const std::string json = slurp(out / "metrics.json");
  EXPECT_NE(json.find("\"success_rate\":"), std::string::npos) << json;
  EXPECT_NE(json.find("\"cases\": 7"), std::string::npos) << json;
  EXPECT_NE(json.find("\"failures\":"), std::string::npos);
  // Header, the 3 half-turns and 4 random cases.
  const std::string csv = slurp(out / "sweep.csv");
  EXPECT_EQ(countLines(csv), 1 + 7);
  EXPECT_NE(csv.find("\n0,half_turn_x,"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "log.csv"));
}

TEST_F(PaperCli, RunAttitudeSweepFliesTheSweep) {
  const fs::path out = dir_ / "run_sweep";
  // The whole default sweep (1003 cases), each cut to 0.05 s after the attitude is set.
  const Result r =
      run("run attitude_sweep --controller geometric --duration 0.05 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string json = slurp(out / "metrics.json");
  EXPECT_NE(json.find("\"success_rate\":"), std::string::npos) << json;
  EXPECT_NE(json.find("\"cases\": 1003"), std::string::npos) << json;
}

// `--hover-altitude` moves the start (and the hover the cases must return to) up; the metrics
// say where the cases started, and a height that is not one is a usage error naming the option.
TEST_F(PaperCli, SweepHoverAltitudeMovesTheStart) {
  const fs::path out = dir_ / "high";
  const Result r = run("sweep --controller geometric --count 1 --window 1 --hover-altitude 30 "
                       "--out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string json = slurp(out / "metrics.json");
  const std::size_t at = json.find("\"hover_m\"");
  ASSERT_NE(at, std::string::npos) << json;
  EXPECT_NE(json.find("30.0", at), std::string::npos) << json;
  EXPECT_LT(json.find("30.0", at), json.find(']', at)) << json;
  const Result bad = run("sweep --controller geometric --count 1 --hover-altitude -1");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--hover-altitude"), std::string::npos) << bad.err;
}

// `sweep --case N` flies that case alone, as the full sweep flies it, and logs it in full; a case
// outside the sweep is a usage error that names the range.
TEST_F(PaperCli, SweepCaseFliesOneCaseWithItsLog) {
  const fs::path out = dir_ / "case";
  const Result r =
      run("sweep --controller geometric --count 4 --window 1 --case 6 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("case 6 (random"), std::string::npos) << r.out;
  // Event at 0.5 s plus the 1 s window, at 200 Hz, both ends (the geometric controller does not
  // crash in this case, which would end the log early).
  EXPECT_EQ(countLines(slurp(out / "log.csv")), 1 + 301);
  EXPECT_NE(slurp(out / "metrics.json").find("\"altitude_loss_m\""), std::string::npos);
  const Result bad = run("sweep --controller geometric --count 4 --case 7 --out " + out.string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--case 7: the sweep has cases 0..6"), std::string::npos) << bad.err;
}

}  // namespace
