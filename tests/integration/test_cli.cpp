// The so3nmpc executable: help, list, a real run with its files, and clear non-zero exits
// for unknown names, bad numbers and bad files.
#include <gtest/gtest.h>

#include "testing/cli_fixture.hpp"
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using so3nmpc::testing::slurp;
using Result = so3nmpc::testing::CliResult;

class Cli : public so3nmpc::testing::CliTest {};

TEST_F(Cli, HelpWorks) {
  const Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("run"), std::string::npos);
  EXPECT_NE(r.out.find("list"), std::string::npos);
  const Result rr = run("run --help");
  EXPECT_EQ(rr.code, 0);
  for (const char* opt : {"--controller", "--vehicle", "--out", "--seed", "--duration", "--noise",
                          "--delay-ms"}) {
    EXPECT_NE(rr.out.find(opt), std::string::npos) << opt;
  }
  EXPECT_NE(run("").code, 0);  // a subcommand is required
}

TEST_F(Cli, ListNamesScenariosAndControllers) {
  const Result r = run("list");
  EXPECT_EQ(r.code, 0);
  for (const char* name : {"hover", "step", "geometric"})
    EXPECT_NE(r.out.find(name), std::string::npos) << name;
}

TEST_F(Cli, RunWritesLogAndMetrics) {
  const fs::path out = dir_ / "hover";
  const Result r = run("run hover --controller geometric --duration 2 --seed 3 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("hover/geometric"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find('\r'), std::string::npos);  // no progress line when not on a terminal
  const std::string log = slurp(out / "log.csv");
  std::istringstream lines(log);
  std::string header, line;
  std::getline(lines, header);
  for (const char* col : {"t_s", "p_x_m", "v_z_m_s", "q_w", "R_WB_22", "omega_x_rad_s", "p_ref_x_m",
                          "yaw_ref_rad", "R_d_00", "thrust_cmd_0_N", "thrust_5_N", "compute_time_us",
                          "qp_iterations", "objective", "max_slack", "governed", "spin_target",
                          "recovery_law", "status"}) {
    EXPECT_NE(header.find(col), std::string::npos) << col;
  }
  int rows = 0;
  while (std::getline(lines, line)) ++rows;
  EXPECT_EQ(rows, 401);  // 2 s at 200 Hz, both ends
  const std::string metrics = slurp(out / "metrics.json");
  for (const char* key : {"\"altitude_loss_m\"", "\"recovery_time_s\"", "\"rms_position_error_m\"",
                          "\"max_position_error_m\"", "\"rms_heading_error_rad\"", "\"crashed\"",
                          "\"solve_time_us\"", "\"median\"", "\"p99\"", "\"qp_iterations\"",
                          "\"relaxed_steps\"", "\"thrust_saturated_fraction\"", "\"seed\": 3"}) {
    EXPECT_NE(metrics.find(key), std::string::npos) << key;
  }
  EXPECT_NE(metrics.find("\"crashed\": false"), std::string::npos);
}

TEST_F(Cli, StepRunReportsOvershootAndTheVehicleFileIsUsed) {
  const fs::path out = dir_ / "step";
  const std::string vehicle = std::string(SO3NMPC_CONFIG_DIR) + "/vehicles/rotors_firefly.yaml";
  const Result r = run("run step --vehicle " + vehicle + " --noise --delay-ms 5 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string metrics = slurp(out / "metrics.json");
  EXPECT_NE(metrics.find("\"overshoot_fraction\""), std::string::npos);
  EXPECT_NE(metrics.find("\"settling_time_s\""), std::string::npos);
  EXPECT_NE(metrics.find("\"noise\": true"), std::string::npos);
  EXPECT_NE(metrics.find("\"delay_ms\": 5"), std::string::npos);
  EXPECT_EQ(metrics.find("\"vehicle\": \"asctec_firefly\""), std::string::npos);
}

TEST_F(Cli, UnknownScenarioOrControllerIsNamed) {
  Result r = run("run hovr --out " + (dir_ / "x").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("hovr"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("hover"), std::string::npos) << r.err;  // the known names are listed
  r = run("run hover --controller pid --out " + (dir_ / "x").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("pid"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("geometric"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "x" / "log.csv"));
}

TEST_F(Cli, BadNumbersAreRejected) {
  for (const char* args : {"run hover --duration abc", "run hover --duration -1",
                           "run hover --seed minus", "run hover --delay-ms -3",
                           "run hover --delay-ms 1e9"}) {
    const Result r = run(std::string(args) + " --out " + (dir_ / "x").string());
    EXPECT_NE(r.code, 0) << args;
    EXPECT_FALSE(r.err.empty()) << args;
    EXPECT_EQ(r.err.find("terminate"), std::string::npos) << r.err;
  }
}

TEST_F(Cli, BadVehicleFileIsNamed) {
  const std::string missing = (dir_ / "no_such_vehicle.yaml").string();
  Result r = run("run hover --vehicle " + missing + " --out " + (dir_ / "x").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("no_such_vehicle.yaml"), std::string::npos) << r.err;
  const fs::path bad = dir_ / "negative_mass.yaml";
  std::ofstream(bad) << "name: broken\nmass_kg: -1.0\n";
  r = run("run hover --vehicle " + bad.string() + " --out " + (dir_ / "x").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("negative_mass.yaml"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("terminate"), std::string::npos) << r.err;
}

TEST_F(Cli, UnwritableOutputDirectoryIsNamed) {
  const fs::path file = dir_ / "a_file";
  std::ofstream(file) << "x";
  const Result r = run("run hover --duration 0.1 --out " + (file / "sub").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("a_file"), std::string::npos) << r.err;
}

}  // namespace
