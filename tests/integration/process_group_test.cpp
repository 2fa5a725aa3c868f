// ProcessGroup (services/runtime/.../launch/process_group.hpp): spawning, log capture, kill,
// restart, stop with grace and SIGKILL, exec failures, and the safety nets that leave no process
// behind when the supervisor dies (PR_SET_PDEATHSIG, signal handler, atexit).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "cdpr/integration/test_environment.hpp"
#include "cdpr/runtime/launch/process_group.hpp"

namespace cdpr::integration {
namespace {

using namespace std::chrono_literals;
using launch::process_alive;
using launch::ProcessGroup;
using launch::ProcessSpec;

ProcessSpec shell(const std::string& name, const std::string& script) {
  ProcessSpec spec;
  spec.name = name;
  spec.executable = "/bin/sh";
  spec.arguments = {"-c", script};
  return spec;
}

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool eventually_dead(pid_t pid, std::chrono::milliseconds timeout = 5000ms) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (process_alive(pid)) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

launch::ProcessGroupOptions local_options(const TestEnvironment& env) {
  launch::ProcessGroupOptions options;
  options.log_directory = env.log_directory();
  options.grace = 1000ms;
  return options;  // no DDS: wait_ready only checks that processes run
}

TEST(ProcessGroup, CapturesOutputAndEnvironmentAndReportsTheExitCode) {
  TestEnvironment env;
  ProcessGroup group(local_options(env));
  ProcessSpec spec = shell("talker", "echo out-$GREETING; echo err-line >&2; exit 3");
  spec.environment = {"GREETING=hello"};
  const pid_t pid = group.start(spec);
  ASSERT_GT(pid, 0);
  const auto status = group.wait_exit("talker", 10s);
  ASSERT_TRUE(status.has_value());
  ASSERT_TRUE(WIFEXITED(*status));
  EXPECT_EQ(WEXITSTATUS(*status), 3);
  const launch::ProcessInfo info = group.info("talker");
  EXPECT_FALSE(info.running);
  EXPECT_EQ(info.exit_code, 3);
  EXPECT_NE(slurp(info.stdout_log).find("out-hello"), std::string::npos);
  EXPECT_NE(slurp(info.stderr_log).find("err-line"), std::string::npos);
  EXPECT_NE(group.stderr_tail("talker").find("err-line"), std::string::npos);
  EXPECT_FALSE(process_alive(pid));
}

TEST(ProcessGroup, KillRestartAndStopAllLeaveNothingBehind) {
  TestEnvironment env;
  std::vector<pid_t> pids;
  {
    ProcessGroup group(local_options(env));
    pids.push_back(group.start(shell("a", "exec sleep 30")));
    pids.push_back(group.start(shell("b", "sleep 30 & wait")));  // b has a child in its group
    EXPECT_THROW(group.start(shell("a", "true")), std::invalid_argument);  // still running
    ASSERT_TRUE(group.wait_ready({"a", "b"}, 1s));
    EXPECT_TRUE(group.running("a"));

    EXPECT_TRUE(group.kill("a", SIGKILL));
    const auto status = group.wait_exit("a", 5s);
    ASSERT_TRUE(status.has_value());
    EXPECT_TRUE(WIFSIGNALED(*status));
    EXPECT_EQ(group.info("a").term_signal, SIGKILL);
    EXPECT_FALSE(group.kill("a", SIGTERM));

    const pid_t restarted = group.restart("a");
    pids.push_back(restarted);
    EXPECT_NE(restarted, pids[0]);
    EXPECT_EQ(group.info("a").starts, 2);
    EXPECT_TRUE(group.running("a"));

    EXPECT_TRUE(group.stop_all(2s).empty());  // sh and sleep end on SIGTERM
    for (const auto& p : group.processes()) EXPECT_FALSE(p.running) << p.name;
  }
  for (const pid_t pid : pids) EXPECT_TRUE(eventually_dead(pid)) << pid;
}

TEST(ProcessGroup, SigkillsAChildThatIgnoresSigtermAfterTheGrace) {
  TestEnvironment env;
  pid_t pid = -1;
  {
    ProcessGroup group(local_options(env));
    pid = group.start(shell("stubborn", "trap '' TERM; echo armed; while true; do sleep 0.05; done"));
    // Wait until the trap is installed.
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (slurp(group.info("stubborn").stdout_log).find("armed") == std::string::npos &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(5ms);
    }
    const auto begin = std::chrono::steady_clock::now();
    EXPECT_FALSE(group.stop("stubborn", 300ms));  // needed SIGKILL
    EXPECT_LT(std::chrono::steady_clock::now() - begin, 5s);
    EXPECT_EQ(group.info("stubborn").term_signal, SIGKILL);
  }
  EXPECT_TRUE(eventually_dead(pid));
}

TEST(ProcessGroup, ExecFailuresAndMissingExecutablesThrow) {
  TestEnvironment env;
  ProcessGroup group(local_options(env));
  ProcessSpec missing;
  missing.name = "missing";
  missing.executable = "/nonexistent/cdpr-nothing";
  EXPECT_THROW(group.start(missing), std::invalid_argument);
  ProcessSpec not_executable;
  not_executable.name = "text";
  not_executable.executable = cell_file("romp");  // exists, not executable
  EXPECT_THROW(group.start(not_executable), std::invalid_argument);
}

TEST(ProcessGroup, WaitReadyFailsFastWhenAChildExits) {
  TestEnvironment env;
  ProcessGroup group(env.group_options());  // with DDS: waits for a ServiceStatus that never comes
  group.start(shell("quitter", "echo bad configuration >&2; exit 3"));
  const auto begin = std::chrono::steady_clock::now();
  const launch::ReadyResult ready = group.wait_ready({"quitter"}, 20s);
  EXPECT_FALSE(ready);
  EXPECT_LT(std::chrono::steady_clock::now() - begin, 10s);
  EXPECT_NE(ready.message.find("exited with code 3"), std::string::npos) << ready.message;
  EXPECT_NE(ready.message.find("bad configuration"), std::string::npos) << ready.message;

  group.start(shell("silent", "exec sleep 30"));
  const launch::ReadyResult timeout = group.wait_ready({"silent"}, 300ms);
  EXPECT_FALSE(timeout);
  EXPECT_NE(timeout.message.find("no ServiceStatus"), std::string::npos) << timeout.message;
}

// The supervisor dies in three ways; its child must die with it each time.
enum class Death { kSigkill, kSigterm, kExit };

pid_t orphan_after(Death death) {
  int fds[2];
  if (::pipe(fds) != 0) return -1;
  std::fflush(nullptr);  // no duplicated stdio buffers in the forked supervisor
  const pid_t supervisor = ::fork();
  if (supervisor == 0) {
    ::close(fds[0]);
    launch::ProcessGroupOptions options;
    options.log_directory = std::filesystem::temp_directory_path();
    auto* group = new ProcessGroup(options);  // deliberately never destroyed
    ProcessSpec spec;
    spec.name = "orphan-" + std::to_string(::getpid());
    spec.executable = "/bin/sleep";
    spec.arguments = {"30"};
    pid_t child = -1;
    try {
      child = group->start(spec);
    } catch (...) {
    }
    ssize_t written = ::write(fds[1], &child, sizeof child);
    (void)written;
    switch (death) {
      case Death::kSigkill: ::raise(SIGKILL); break;   // only PR_SET_PDEATHSIG helps
      case Death::kSigterm: ::raise(SIGTERM); break;   // the signal safety net
      case Death::kExit: std::exit(0);                 // the atexit safety net
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  pid_t child = -1;
  ssize_t got = ::read(fds[0], &child, sizeof child);
  ::close(fds[0]);
  int status = 0;
  ::waitpid(supervisor, &status, 0);
  return got == sizeof child ? child : -1;
}

TEST(ProcessGroup, ChildrenDieWithTheSupervisorEvenWhenItIsKilled) {
  for (const Death death : {Death::kSigkill, Death::kSigterm, Death::kExit}) {
    const pid_t child = orphan_after(death);
    ASSERT_GT(child, 0);
    EXPECT_TRUE(eventually_dead(child)) << "death mode " << static_cast<int>(death) << ", pid " << child;
  }
}

}  // namespace
}  // namespace cdpr::integration
