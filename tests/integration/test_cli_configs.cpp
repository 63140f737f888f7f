// --nmpc-config and --position-config: the files change the controller that flies, and a bad
// or missing file stops the command with a message naming the file and field.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "testing/cli_fixture.hpp"

namespace {

using so3nmpc::testing::slurp;

/// The log without its timing column (compute_time_us differs from run to run).
std::string flightOf(const std::string& csv) {
  std::stringstream in(csv);
  std::string line, out;
  int time_column = -1;
  while (std::getline(in, line)) {
    std::stringstream fields(line);
    std::string f;
    for (int i = 0; std::getline(fields, f, ','); ++i) {
      if (time_column < 0 && f == "compute_time_us") time_column = i;
      if (i != time_column) out += f + ",";
    }
    out += "\n";
  }
  return out;
}

class CliConfigs : public so3nmpc::testing::CliTest {};

TEST_F(CliConfigs, ShippedConfigsFlyLikeTheDefaults) {
  const std::string cfg = SO3NMPC_CONFIG_DIR;
  const auto a = run("run hover --controller nmpc --duration 1 --out " + (dir_ / "a").string());
  const auto b = run("run hover --controller nmpc --duration 1 --nmpc-config " + cfg +
                     "/controllers/nmpc.yaml --position-config " + cfg +
                     "/controllers/position_lqr.yaml --out " + (dir_ / "b").string());
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  const std::string a_log = flightOf(slurp(dir_ / "a" / "log.csv"));
  EXPECT_GT(a_log.size(), 1000u);
  EXPECT_EQ(a_log, flightOf(slurp(dir_ / "b" / "log.csv")));
}

TEST_F(CliConfigs, PositionWeightsChangeTheFlight) {
  // A much softer altitude loop: the step's log must differ from the default one.
  std::ofstream(dir_ / "soft.yaml") << "z: {q_int: 0.01, q_pos: 1, q_vel: 1, r: 1}\n";
  const auto a = run("run step --controller nmpc --duration 2 --out " + (dir_ / "a").string());
  const auto b = run("run step --controller nmpc --duration 2 --position-config " +
                     (dir_ / "soft.yaml").string() + " --out " + (dir_ / "b").string());
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_NE(flightOf(slurp(dir_ / "a" / "log.csv")), flightOf(slurp(dir_ / "b" / "log.csv")));
}

TEST_F(CliConfigs, BadFilesAreNamed) {
  std::ofstream(dir_ / "bad_nmpc.yaml") << "governor:\n  tilt_acceleration_fraction: 3\n";
  auto r = run("run hover --controller nmpc --nmpc-config " + (dir_ / "bad_nmpc.yaml").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("bad_nmpc.yaml:2: governor.tilt_acceleration_fraction"), std::string::npos)
      << r.err;
  std::ofstream(dir_ / "bad_pos.yaml") << "thrust_margin: 2\n";
  r = run("compare hover --position-config " + (dir_ / "bad_pos.yaml").string() + " --out " +
          (dir_ / "c").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("bad_pos.yaml:1: thrust_margin"), std::string::npos) << r.err;
  r = run("sweep --count 1 --nmpc-config " + (dir_ / "missing.yaml").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.err.find("missing.yaml"), std::string::npos) << r.err;
}

}  // namespace
