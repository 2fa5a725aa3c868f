#include "command_registry.hpp"

#include <algorithm>

namespace cdpr::tools {

namespace {
std::vector<CommandInfo>& registry() {
  static std::vector<CommandInfo> commands;
  return commands;
}
}  // namespace

CommandRegistration::CommandRegistration(std::string name, std::string description,
                                         CommandSetup setup) {
  registry().push_back({std::move(name), std::move(description), std::move(setup)});
}

const std::vector<CommandInfo>& registered_commands() {
  auto& commands = registry();
  std::sort(commands.begin(), commands.end(),
            [](const CommandInfo& a, const CommandInfo& b) { return a.name < b.name; });
  return commands;
}

}  // namespace cdpr::tools
