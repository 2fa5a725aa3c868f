#include "cdpr/integration/launcher_process.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

namespace cdpr::integration {
namespace fs = std::filesystem;

fs::path launcher_executable() { return binary_dir() / "services" / "launcher" / "cdpr-launch"; }

launch::ProcessSpec launcher_process(const TestEnvironment& env, const std::vector<std::string>& arguments) {
  launch::ProcessSpec spec;
  spec.name = "launcher";
  spec.executable = launcher_executable();
  spec.arguments = {cell_file(env.cell()).string(), "--domain", std::to_string(env.domain_id()), "--partition",
                    env.partition()};
  spec.arguments.insert(spec.arguments.end(), arguments.begin(), arguments.end());
  spec.environment = {"CDPR_CYCLONEDDS_CONFIG=" + cyclonedds_config().string()};
  spec.unset_environment = {"CYCLONEDDS_URI", "CDPR_DOMAIN"};
  return spec;
}

int exit_code(const std::optional<int>& wait_status) {
  if (!wait_status) return -1;
  if (WIFEXITED(*wait_status)) return WEXITSTATUS(*wait_status);
  if (WIFSIGNALED(*wait_status)) return 128 + WTERMSIG(*wait_status);
  return -1;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

namespace {

// (pid, command line with spaces for NULs) of every process.
std::vector<std::pair<int, std::string>> command_lines() {
  std::vector<std::pair<int, std::string>> result;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator("/proc", error)) {
    const std::string name = entry.path().filename();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = read_text(entry.path() / "cmdline");
    std::replace(cmdline.begin(), cmdline.end(), '\0', ' ');
    const int pid = std::stoi(name);
    if (pid != ::getpid() && !cmdline.empty()) result.emplace_back(pid, std::move(cmdline));
  }
  return result;
}

}  // namespace

std::vector<int> processes_mentioning(const std::string& needle) {
  std::vector<int> pids;
  for (const auto& [pid, cmdline] : command_lines()) {
    if (cmdline.find(needle) != std::string::npos) pids.push_back(pid);
  }
  return pids;
}

int find_process(const std::string& executable, const std::string& needle) {
  for (const auto& [pid, cmdline] : command_lines()) {
    const std::string first = cmdline.substr(0, cmdline.find(' '));
    if (first.size() >= executable.size() && first.compare(first.size() - executable.size(), executable.size(), executable) == 0 &&
        cmdline.find(needle) != std::string::npos) {
      return pid;
    }
  }
  return -1;
}

}  // namespace cdpr::integration
