// so3nmpc list: the scenarios and controllers, one line each with its description.
#include <cstdio>

#include "commands.hpp"
#include "so3nmpc/scenario/controller_factory.hpp"
#include "so3nmpc/scenario/registry.hpp"

namespace so3nmpc::cli {

Command addListCommand(CLI::App& parent) {
  CLI::App* app = parent.add_subcommand("list", "List the scenarios and controllers");
  return {app, [] {
            std::printf("scenarios:\n");
            for (const ScenarioEntry& e : scenarioRegistry())
              std::printf("  %-24s %s\n", e.name.c_str(), e.description.c_str());
            std::printf("controllers:\n");
            for (const ControllerEntry& e : controllerRegistry())
              std::printf("  %-24s %s\n", e.name.c_str(), e.description.c_str());
            return kExitOk;
          }};
}

}  // namespace so3nmpc::cli
