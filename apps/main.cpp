// so3nmpc: the command-line front end. Subcommands live in apps/cmd_<name>.cpp; adding one
// is a file plus one line in the list below.
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <vector>

#include "commands.hpp"

int main(int argc, char** argv) {
  using namespace so3nmpc::cli;
  CLI::App app{"so3nmpc: cascaded NMPC on SO(3) for multicopters - simulator and tools"};
  app.require_subcommand(1);
  const std::vector<Command> commands = {
      addListCommand(app),
      addRunCommand(app),
      addCompareCommand(app),
      addSweepCommand(app),
      addBenchCommand(app),
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // prints help or the parse error
    return code == 0 ? kExitOk : kExitUsage;
  }
  for (const Command& c : commands) {
    if (!c.app->parsed()) continue;
    try {
      return c.run();
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "so3nmpc: error: %s\n", e.what());
      return kExitUsage;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "so3nmpc: error: %s\n", e.what());
      return kExitFailure;
    }
  }
  return kExitUsage;
}
