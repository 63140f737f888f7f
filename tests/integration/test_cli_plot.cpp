// tools/plot_log.py on a log the CLI just wrote: every figure appears as a real PNG, and a
// file that is not a log is refused with a message. Skipped without python3 + matplotlib.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

int sh(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// An interpreter that can import matplotlib, or "".
std::string pythonWithMatplotlib() {
  for (const char* py : {"python3", "/usr/bin/python3"}) {
    if (sh(std::string(py) + " -c 'import matplotlib' > /dev/null 2>&1") == 0) return py;
  }
  return "";
}

bool isPng(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  char magic[8] = {};
  f.read(magic, 8);
  return f && std::string(magic + 1, 3) == "PNG" && fs::file_size(p) > 5000;
}

TEST(PlotLog, DrawsEveryFigureFromARunLog) {
  if (std::string(SO3NMPC_CLI_PATH).empty()) GTEST_SKIP() << "CLI not built";
  const std::string py = pythonWithMatplotlib();
  if (py.empty()) GTEST_SKIP() << "no python3 with matplotlib";
  const fs::path dir = fs::temp_directory_path() / ("so3nmpc_plot_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string tool = std::string(SO3NMPC_CONFIG_DIR) + "/../tools/plot_log.py";
  ASSERT_EQ(sh(std::string(SO3NMPC_CLI_PATH) + " run step --duration 3 --out " + dir.string() +
               " > /dev/null"),
            0);
  ASSERT_EQ(sh(py + " " + tool + " " + (dir / "log.csv").string() + " --out " +
               (dir / "fig").string() + " --prefix step_ > " + (dir / "plot.txt").string() +
               " 2>&1"),
            0);
  for (const char* name : {"position", "attitude", "rates", "thrusts", "compute_time", "path3d"}) {
    EXPECT_TRUE(isPng(dir / "fig" / (std::string("step_") + name + ".png"))) << name;
  }
  // Not a log: a clear refusal, not a traceback.
  std::ofstream(dir / "junk.csv") << "a,b\n1,2\n";
  const fs::path err = dir / "err.txt";
  EXPECT_NE(sh(py + " " + tool + " " + (dir / "junk.csv").string() + " --out " +
               (dir / "fig2").string() + " 2> " + err.string()),
            0);
  std::ifstream e(err);
  const std::string text((std::istreambuf_iterator<char>(e)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("missing column"), std::string::npos) << text;
  EXPECT_EQ(text.find("Traceback"), std::string::npos) << text;
  fs::remove_all(dir);
}

}  // namespace
