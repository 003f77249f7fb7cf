#include "harness/app/commands.h"

#include <map>

namespace qwr::app {
namespace {

std::map<CLI::App*, std::function<int()>>& Handlers() {
  static std::map<CLI::App*, std::function<int()>> handlers;
  return handlers;
}

}  // namespace

void AddCommand(CLI::App& app, CLI::App* sub, std::function<int()> run) {
  Handlers()[sub] = std::move(run);
}

int RunSelected(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands()) {
    // nested groups (`qwr db ls`) select their own leaf
    for (CLI::App* leaf : sub->get_subcommands()) {
      if (auto it = Handlers().find(leaf); it != Handlers().end()) return it->second();
    }
    if (auto it = Handlers().find(sub); it != Handlers().end()) return it->second();
  }
  return 0;
}

void RegisterCommands(CLI::App& app) {
  // one line per command family; the order is the order `qwr --help` prints
  (void)app;
}

}  // namespace qwr::app
