#pragma once
// Subcommands of the cdpr tool register themselves here from their own translation unit:
//   static const cdpr::tools::CommandRegistration reg{"igm", "...", &setup_igm};

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace cdpr::tools {

// Adds the subcommand's options to `command` and sets its callback.
using CommandSetup = std::function<void(CLI::App& command)>;

struct CommandInfo {
  std::string name;
  std::string description;
  CommandSetup setup;
};

class CommandRegistration {
 public:
  CommandRegistration(std::string name, std::string description, CommandSetup setup);
};

[[nodiscard]] const std::vector<CommandInfo>& registered_commands();

}  // namespace cdpr::tools
