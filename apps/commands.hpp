#pragma once
// The CLI's subcommands. Each lives in its own apps/cmd_<name>.cpp and registers itself on
// the main App; main.cpp lists them (one line each) and runs the one that was parsed.
#include <CLI/CLI.hpp>
#include <functional>

namespace so3nmpc::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;  ///< the command ran but failed (I/O, files, numerics)
inline constexpr int kExitUsage = 2;    ///< bad arguments: unknown names, bad numbers

/// A registered subcommand: its CLI11 App and what to run when it is selected.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command addListCommand(CLI::App& parent);
Command addRunCommand(CLI::App& parent);
Command addCompareCommand(CLI::App& parent);
Command addSweepCommand(CLI::App& parent);
Command addBenchCommand(CLI::App& parent);

}  // namespace so3nmpc::cli
