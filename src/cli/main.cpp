// soydem command-line entry point: collects the registered sub-commands and turns
// user errors into "error: ..." with exit status 2.
#include "cli/commands.hpp"
#include "soydem/runner.hpp"
#include "soydem/types.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstdio>
#include <exception>

namespace soydem::cli {

std::vector<std::pair<std::string, CommandSetup>>& command_registry() {
  static std::vector<std::pair<std::string, CommandSetup>> registry;
  return registry;
}

CommandRegistrar::CommandRegistrar(std::string sort_key, CommandSetup setup) {
  command_registry().emplace_back(std::move(sort_key), std::move(setup));
}

}  // namespace soydem::cli

SOYDEM_START_WITH_HUGE_PAGES();

int main(int argc, char** argv) {
  soydem::return_freed_memory_promptly();
  CLI::App app{"soydem - discrete element simulation of soybean seeds and other grains"};
  app.set_version_flag("--version", std::string("soydem ") + SOYDEM_VERSION);
  app.require_subcommand(1);
  auto& registry = soydem::cli::command_registry();
  std::sort(registry.begin(), registry.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [key, setup] : registry) setup(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const soydem::Error& e) {
    std::fflush(stdout);
    fmt::print(stderr, "error: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    fmt::print(stderr, "internal error: {}\n", e.what());
    return 3;
  }
  return 0;
}
