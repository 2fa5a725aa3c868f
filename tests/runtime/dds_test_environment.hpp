#pragma once
// Shared helpers of tests/runtime: a domain and partition of the running test, the checked-in
// loopback configuration, bounded polling, child processes.

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cdpr/runtime/dds/domain_config.hpp"

extern char** environ;

namespace cdpr::runtime::test {

using namespace std::chrono_literals;

// Upper bound of every wait for discovery or delivery on loopback.
inline constexpr std::chrono::seconds kDiscoveryTimeout{10};

// Domain of this test process: CDPR_TEST_DOMAIN, else derived from the pid (1..200). Tests of
// other processes that land on the same domain are separated by their partitions.
inline std::uint32_t test_domain_id() {
  if (const char* value = std::getenv("CDPR_TEST_DOMAIN")) return static_cast<std::uint32_t>(std::atoi(value));
  return 1U + static_cast<std::uint32_t>(::getpid()) % 200U;
}

inline dds::DomainConfig test_domain() {
  return dds::domain_config_from_file(test_domain_id(), CDPR_TEST_CYCLONEDDS_XML);
}

// A partition unique to this test and process: "<prefix>-<Suite>-<Test>-<pid>".
inline std::string unique_partition(const std::string& prefix = "cell") {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = prefix + "-" + info->test_suite_name() + "-" + info->name() + "-" + std::to_string(::getpid());
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  return name;
}

// Polls `condition` every millisecond until true or `timeout`; returns its last value.
inline bool eventually(const std::function<bool()>& condition, std::chrono::nanoseconds timeout = kDiscoveryTimeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return condition();
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

// A child process running tests/runtime/peer_process.cpp, killed (SIGKILL) if still running at
// destruction.
class ChildProcess {
 public:
  explicit ChildProcess(std::vector<std::string> arguments) {
    arguments.insert(arguments.begin(), CDPR_TEST_PEER);
    std::vector<char*> argv;
    for (auto& argument : arguments) argv.push_back(argument.data());
    argv.push_back(nullptr);
    if (::posix_spawn(&pid_, argv[0], nullptr, nullptr, argv.data(), environ) != 0) pid_ = -1;
  }
  ~ChildProcess() {
    if (running()) {
      ::kill(pid_, SIGKILL);
      (void)wait_exit(5s);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] bool started() const { return pid_ > 0; }
  [[nodiscard]] bool running() const { return pid_ > 0 && !status_; }
  void signal(int number) const { ::kill(pid_, number); }

  // The wait status once the child exited within `timeout`.
  std::optional<int> wait_exit(std::chrono::nanoseconds timeout) {
    if (status_) return status_;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    do {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        status_ = status;
        return status_;
      }
      std::this_thread::sleep_for(2ms);
    } while (std::chrono::steady_clock::now() < deadline);
    return std::nullopt;
  }

 private:
  pid_t pid_{-1};
  std::optional<int> status_;
};

}  // namespace cdpr::runtime::test
