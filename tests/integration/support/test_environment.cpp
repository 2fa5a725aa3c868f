#include "cdpr/integration/test_environment.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>

namespace cdpr::integration {

std::filesystem::path source_dir() { return CDPR_INTEGRATION_SOURCE_DIR; }
std::filesystem::path binary_dir() { return CDPR_INTEGRATION_BINARY_DIR; }
std::filesystem::path cyclonedds_config() { return source_dir() / "deploy" / "cyclonedds" / "local.xml"; }
std::filesystem::path cell_file(const std::string& cell) { return source_dir() / "deploy" / "cells" / (cell + ".textproto"); }
std::filesystem::path results_dir() { return binary_dir() / "tests" / "integration" / "results"; }

std::filesystem::path service_executable(const std::string& service) {
  std::string variable = "CDPR_" + service + "_EXECUTABLE";
  std::transform(variable.begin(), variable.end(), variable.begin(),
                 [](unsigned char c) { return c == '-' ? '_' : static_cast<char>(std::toupper(c)); });
  if (const char* value = std::getenv(variable.c_str()); value != nullptr && *value != '\0') return value;
  return binary_dir() / "services" / service / ("cdpr-" + service);
}

std::uint32_t domain_id_for(std::string_view test_name, pid_t pid) {
  std::uint64_t hash = 1469598103934665603ULL;  // FNV-1a
  const std::string key = std::string(test_name) + ":" + std::to_string(pid);
  for (const unsigned char c : key) {
    hash ^= c;
    hash *= 1099511628211ULL;
  }
  return 1U + static_cast<std::uint32_t>(hash % dds::kMaxDomainId);  // 1 .. 232
}

TestEnvironment::TestEnvironment(std::string cell) : cell_(std::move(cell)) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  test_name_ = info != nullptr ? std::string(info->test_suite_name()) + "." + info->name() : "NoTest";
  for (char& c : test_name_) {
    if (c == '/') c = '_';
  }
  const pid_t pid = ::getpid();
  std::uint32_t domain_id = domain_id_for(test_name_, pid);
  if (const char* value = std::getenv("CDPR_TEST_DOMAIN"); value != nullptr && *value != '\0') {
    domain_id = static_cast<std::uint32_t>(std::strtoul(value, nullptr, 10));
  }
  domain_ = dds::domain_config_from_file(domain_id, cyclonedds_config());
  partition_ = cell_ + "-" + test_name_ + "-" + std::to_string(pid);
  std::replace(partition_.begin(), partition_.end(), '.', '-');
  log_directory_ = binary_dir() / "tests" / "integration" / "logs" / (test_name_ + "-" + std::to_string(pid));
  std::filesystem::create_directories(log_directory_);
}

launch::ProcessGroupOptions TestEnvironment::group_options() const {
  launch::ProcessGroupOptions options;
  options.log_directory = log_directory_;
  options.domain = domain_;
  options.partition = partition_;
  return options;
}

launch::ProcessSpec TestEnvironment::service(const std::string& service, std::vector<std::string> arguments) const {
  launch::ProcessSpec spec;
  spec.name = service;
  spec.executable = service_executable(service);
  spec.arguments = {"--cell", cell_file(cell_).string(), "--domain", std::to_string(domain_.domain_id),
                    "--partition", partition_, "--log-level", "info"};
  spec.arguments.insert(spec.arguments.end(), arguments.begin(), arguments.end());
  spec.environment = {"CDPR_CYCLONEDDS_CONFIG=" + cyclonedds_config().string()};
  spec.unset_environment = {"CYCLONEDDS_URI", "CDPR_DOMAIN"};
  return spec;
}

launch::ProcessSpec sim_process(const TestEnvironment& environment, const SimArguments& arguments) {
  std::vector<std::string> a = {"--mode", arguments.mode, "--lockstep-timeout-ms", std::to_string(arguments.lockstep_timeout_ms),
                                "--lockstep-start-timeout-ms", std::to_string(arguments.lockstep_start_timeout_ms)};
  if (!arguments.load.empty()) a.insert(a.end(), {"--load", arguments.load});
  if (!arguments.start_pose.empty()) a.insert(a.end(), {"--start-pose", arguments.start_pose});
  if (!arguments.start_motors.empty()) a.insert(a.end(), {"--start-motors", arguments.start_motors});
  if (arguments.seed) a.insert(a.end(), {"--seed", std::to_string(*arguments.seed)});
  if (arguments.require_safety) a.emplace_back("--require-safety");
  a.insert(a.end(), arguments.extra.begin(), arguments.extra.end());
  return environment.service("sim", std::move(a));
}

std::string run_command(const std::string& command, int& exit_code) {
  std::string out;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) {
    exit_code = -1;
    return out;
  }
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) out += buffer;
  const int status = ::pclose(pipe);
  exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return out;
}

}  // namespace cdpr::integration
