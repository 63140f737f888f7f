// `so3nmpc bench`: the table and the JSON it writes have every horizon and QP solver asked for,
// with ordered, finite statistics; bad arguments fail with a message naming the option.
#include <gtest/gtest.h>

#include "testing/cli_fixture.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using so3nmpc::testing::slurp;
using Result = so3nmpc::testing::CliResult;

class BenchCli : public so3nmpc::testing::CliTest {};

TEST_F(BenchCli, HelpNamesTheOptionsAndTheClock) {
  const Result r = run("bench --help");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* opt : {"--intervals", "--qp", "--steps", "--vehicle", "--config", "--json",
                          "CLOCK_THREAD_CPUTIME_ID"}) {
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
  }
}

TEST_F(BenchCli, TableAndJsonCoverEveryHorizonAndSolver) {
  const fs::path json = dir_ / "bench.json";
  const std::string config = std::string(SO3NMPC_CONFIG_DIR) + "/controllers/nmpc.yaml";
  const Result r = run("bench --intervals 8,4 --qp condensing,riccati --steps 12 --config " +
                       config + " --json " + json.string());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* word : {"prepare", "feedback", "total", "p99", "condensing", "riccati",
                           "load average", "N^"}) {
    EXPECT_NE(r.out.find(word), std::string::npos) << word << "\n" << r.out;
  }
  const nlohmann::json j = nlohmann::json::parse(slurp(json));
  EXPECT_EQ(j.at("steps"), 12);
  EXPECT_EQ(j.at("clock"), "thread_cpu");
  const auto& results = j.at("results");
  ASSERT_EQ(results.size(), 4u);
  const char* const solvers[] = {"condensing", "condensing", "riccati", "riccati"};
  const int horizons[] = {4, 8, 4, 8};  // sorted per solver
  for (std::size_t i = 0; i < results.size(); ++i) {
    const auto& c = results[i];
    EXPECT_EQ(c.at("qp"), solvers[i]);
    EXPECT_EQ(c.at("N"), horizons[i]);
    for (const char* phase : {"prepare_us", "feedback_us", "total_us"}) {
      const double median = c.at(phase).at("median"), p99 = c.at(phase).at("p99"),
                   max = c.at(phase).at("max");
      EXPECT_GT(median, 0.0) << phase;
      EXPECT_LE(median, p99) << phase;
      EXPECT_LE(p99, max) << phase;
      EXPECT_LT(max, 1e7) << phase;  // finite and below 10 s per step
    }
    EXPECT_GE(c.at("total_us").at("max").get<double>(),
              c.at("feedback_us").at("max").get<double>());
    EXPECT_EQ(c.at("fallback_steps"), 0);
    EXPECT_GE(c.at("max_qp_iterations").get<int>(), 1);  // the 30..180 deg starts need QP work
  }
}

TEST_F(BenchCli, BadArgumentsNameTheOption) {
  struct Case {
    const char* args;
    const char* named;
  };
  for (const Case& c : {Case{"bench --intervals 5,0", "--intervals"},
                        Case{"bench --intervals ten", "--intervals"},
                        Case{"bench --intervals 100000", "--intervals"},
                        Case{"bench --qp cholesky", "--qp"}, Case{"bench --steps -5", "--steps"}}) {
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(r.err.find("terminate"), std::string::npos) << r.err;
  }
  const Result r = run("bench --steps 4 --config " + (dir_ / "missing.yaml").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("missing.yaml"), std::string::npos) << r.err;
}

}  // namespace
